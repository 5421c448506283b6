// Allowed: hal/ includes only hal/.
#include "hal/core/status.hpp"
