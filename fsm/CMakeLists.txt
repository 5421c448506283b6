# State machines in three layers, each a folder with a README: hsm/ (the hierarchical state
# machine framework), planners/ (what the missions decide with: the FE explorer and goal loop,
# lighthouses, LH-ALC, GGS, travel legs, the world snapshot they read), missions/ (the machines
# the engine ticks: FE, SAE, navigation, a scripted route, and their options). One library: the
# layers' order (hsm <- planners <- missions) is checked by cmake/check_layers.cmake.
add_library(sae_fsm STATIC
  hsm/hsm.cpp
  planners/frontier_explorer.cpp planners/frontier_goal_loop.cpp planners/lighthouses.cpp
  planners/lh_alc_planner.cpp planners/ggs_planner.cpp planners/travel_planner.cpp
  missions/mission.cpp missions/route_mission.cpp missions/exploration_options.cpp
  missions/fe_mission.cpp missions/sae_options.cpp missions/sae_mission.cpp
  missions/navigate_mission.cpp missions/mission_options.cpp missions/mission_machine.cpp)
target_link_libraries(sae_fsm PUBLIC sae_algos)
