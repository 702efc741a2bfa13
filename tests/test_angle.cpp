#include <gtest/gtest.h>
#include "tcal/angle.hpp"
TEST(Angle, Placeholder) { EXPECT_EQ(tcal::wrap_0_360_deg(360.0), 0.0); }
