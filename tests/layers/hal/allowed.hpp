// Allowed: hal/ includes only hal/.
#include "hal/support/status.hpp"
