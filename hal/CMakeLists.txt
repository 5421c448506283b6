add_library(sae_hal STATIC support/status.cpp support/deterministic_math.cpp support/input_file.cpp
  support/number_text.cpp support/settings_scope.cpp support/settings_registry.cpp support/declared_ranges.cpp
  support/key_value_text.cpp)
# The warning and determinism flags for this tree only (cmake/install.cmake: installed targets
# carry no warning flags).
target_link_libraries(sae_hal PUBLIC $<BUILD_INTERFACE:sae_build_flags>)
