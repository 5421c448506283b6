// Planted for dependency_rule_checker: fsm/ reaching into platform/.
#include "platform/sim/world.hpp"
