// Internal: closes the ISA region isa_begin.h opened.
#if TETCAST_ISA_LEVEL == 1 || TETCAST_ISA_LEVEL == 2
#pragma GCC pop_options
#endif
