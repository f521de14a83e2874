# sources added by the io module
