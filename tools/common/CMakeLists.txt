# Shared by the tools: scoring against simulator ground truth and the output files of a run.
# Only OpenCV's core and imgproc (drawing); PNG files are written with zlib directly, because
# OpenCV's image codecs pull in ~140 shared libraries and ~50 MB of resident memory.
find_package(ZLIB REQUIRED)
add_library(sae_tools_common STATIC scoring.cpp outputs.cpp route.cpp png.cpp json_reader.cpp)
target_link_libraries(sae_tools_common PUBLIC sae_all opencv_core opencv_imgproc ZLIB::ZLIB)
target_include_directories(sae_tools_common SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
