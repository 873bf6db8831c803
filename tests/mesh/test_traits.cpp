#include "support/fixtures.hpp"
#include <chibi/chibi.hpp>
TEST_CASE("placeholder builds") { CHECK(chibi::human_template<double>().joint_count() == 17); }
