#pragma once
#include <cstdint>

namespace gim {
// "No such element": an index, handle or id that refers to nothing.
inline constexpr uint32_t kInvalid = 0xffffffffu;
}  // namespace gim
