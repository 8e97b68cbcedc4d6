#pragma once
// Text for one-line messages.
#include <cstdio>
#include <string>

namespace gim {

// `s` safe for a terminal line: control characters (C0, DEL and C1, U+0080..U+009F) and bytes
// >= 0x7f that do not form valid UTF-8 are written as \xNN (a file name with a newline stays one
// line).
inline std::string printable(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    size_t len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    bool valid = len > 0 && i + len <= s.size();
    for (size_t k = 1; valid && k < len; ++k) valid = (static_cast<unsigned char>(s[i + k]) >> 6) == 2;
    const bool c1 = valid && len == 2 && c == 0xc2 && static_cast<unsigned char>(s[i + 1]) < 0xa0;
    if (valid && c >= 0x20 && c != 0x7f && !c1) {
      out.append(s, i, len);
      i += len - 1;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

}  // namespace gim
