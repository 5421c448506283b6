// Planted for dependency_rule_checker: algos/ reaching up into engine/.
#include <cstdio>

#include "algos/mapping/occupancy_grid.hpp"
#include "engine/engine.hpp"
