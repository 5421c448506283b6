# The hierarchical state machine framework; the SAE mission machine is written on top of it.
add_library(sae_fsm STATIC hsm.cpp mission.cpp)
target_link_libraries(sae_fsm PUBLIC sae_algos)
target_sources(sae_fsm PRIVATE route_mission.cpp)
target_sources(sae_fsm PRIVATE frontier_explorer.cpp frontier_goal_loop.cpp)
target_sources(sae_fsm PRIVATE exploration_options.cpp fe_mission.cpp mission_options.cpp)
target_sources(sae_fsm PRIVATE sae_options.cpp lighthouses.cpp lh_alc_planner.cpp ggs_planner.cpp travel_planner.cpp sae_mission.cpp)
target_sources(sae_fsm PRIVATE navigate_mission.cpp)
