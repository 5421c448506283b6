#pragma once

namespace sae::hal {

// Outcome of one read from a device. `no_new_data` is normal (the device runs slower than the
// tick); `fault` means the device reported an error or returned data that failed its checks.
enum class ReadResult { new_data, no_new_data, fault };

}  // namespace sae::hal
