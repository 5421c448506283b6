#The motion planner(local planner + in - place primitives).Kept apart from sae_algos_planning
#(frontiers, A *, costmap) so that the two evolve independently.
add_library(sae_algos_motion STATIC plan.cpp motion_options.cpp motion_planner.cpp
                                    local_clearance_field.cpp dynamic_window.cpp path_follower.cpp)
    target_link_libraries(sae_algos_motion PUBLIC sae_algos_mapping sae_hal)
