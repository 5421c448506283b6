add_library(sae_hal STATIC core/status.cpp core/deterministic_math.cpp core/input_file.cpp
  core/number_text.cpp core/settings_scope.cpp core/settings_registry.cpp core/declared_ranges.cpp
  core/key_value_text.cpp)
# The warning and determinism flags for this tree only (cmake/install.cmake: installed targets
# carry no warning flags).
target_link_libraries(sae_hal PUBLIC $<BUILD_INTERFACE:sae_build_flags>)
