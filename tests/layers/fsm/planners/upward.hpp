// Planted for dependency_rule_checker: a planner reaching up into the missions.
#include "fsm/missions/sae_options.hpp"
#include "fsm/planners/world_snapshot.hpp"
