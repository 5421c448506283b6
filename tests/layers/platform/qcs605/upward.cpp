// Planted for dependency_rule_checker: the device backend reaching into the simulator, and
// OpenCV in quotes behind an indented directive.
#include "hal/hal.hpp"
#include "platform/sim/world.hpp"
  #  include "opencv2/core.hpp"
