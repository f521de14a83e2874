#include <gtest/gtest.h>

#include <tetcast/render/integrator.h>

TEST(Integrator, Placeholder) { SUCCEED(); }
