#pragma once
// The layout of an IIO buffered scan (Documentation/ABI/testing/sysfs-bus-iio, "scan_elements"):
// each enabled channel's `_type` ("le:s12/16>>4": endianness, signedness, value bits, storage
// bits, shift), its `_index` (the order in the scan), and the natural alignment the kernel
// places each element at (iio_compute_scan_bytes: each element aligned to its storage size, the
// whole scan padded to the largest).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/support/status.hpp"

namespace sae::qcs605 {

struct IioChannelType {
  bool big_endian = false;
  bool is_signed = false;
  int bits = 0;          // value bits
  int storage_bits = 0;  // 8, 16, 32 or 64
  int shift = 0;         // right shift of the stored word before masking to `bits`
  int repeat = 1;        // elements of this channel in a row (X<repeat> in the type)
};

// Parses "[be|le]:[s|u]BITS/STORAGE[XREPEAT]>>SHIFT". The error names the text.
Status parse_iio_type(const std::string& text, IioChannelType& type);

struct IioScanChannel {
  std::string name;  // "anglvel_x", "timestamp" (the scan element without in_ and _en)
  int index = 0;
  IioChannelType type;
  std::size_t offset_bytes = 0;  // in the scan, after alignment
};

// Sorts the channels by index and places them; returns the scan size in bytes.
std::size_t layout_iio_scan(std::vector<IioScanChannel>& channels);

// The value of one element stored at `data` (storage bits, endianness, shift, mask, sign).
std::int64_t decode_iio_element(const std::uint8_t* data, const IioChannelType& type);

}  // namespace sae::qcs605
