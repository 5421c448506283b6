#pragma once
// Minimal PNG writer (8-bit RGB, zlib-compressed), so the tools need neither OpenCV's image codecs
// nor the hundred libraries those pull in (they alone cost ~50 MB of resident memory).
#include <cstdint>
#include <string>

#include "hal/support/status.hpp"

namespace sae::tools {

// `rgb` holds height rows of width pixels, 3 bytes each, top row first.
Status write_png_rgb(const std::string& path, const std::uint8_t* rgb, int width, int height);

}  // namespace sae::tools
