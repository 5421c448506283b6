# An example firmware main built against the installed sae package, as a firmware team would
# (not part of the sae build: CI builds it against `cmake --install`'s output):
#   cmake -S tools/example-firmware -B build/example-firmware -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.25)
project(sae_example_firmware LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(sae 0.1 REQUIRED)
add_executable(example-firmware main.cpp)
# The firmware's own warning policy; sae's does not come with the package.
target_compile_options(example-firmware PRIVATE -Wall -Wextra)
target_link_libraries(example-firmware PRIVATE sae::engine sae::platform_qcs605)
