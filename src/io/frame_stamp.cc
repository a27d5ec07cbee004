#include "io/frame_stamp.h"

#include <ctime>
#include <regex>

namespace percas::detail {

std::int64_t StampFromStem(const std::string& stem) {
  static const std::regex kIso("(\\d{4})(\\d{2})(\\d{2})T(\\d{2})(\\d{2})(\\d{2})(?:\\.(\\d{1,9}))?");
  static const std::regex kNanoseconds("(?:^|\\D)(\\d{16,19})(?:\\D|$)");
  std::smatch m;
  if (std::regex_search(stem, m, kIso)) {
    std::tm tm{};
    tm.tm_year = std::stoi(m[1]) - 1900;
    tm.tm_mon = std::stoi(m[2]) - 1;
    tm.tm_mday = std::stoi(m[3]);
    tm.tm_hour = std::stoi(m[4]);
    tm.tm_min = std::stoi(m[5]);
    tm.tm_sec = std::stoi(m[6]);
    std::int64_t ns = static_cast<std::int64_t>(timegm(&tm)) * 1000000000LL;
    if (m[7].matched) {
      std::string fraction = m[7].str();
      fraction.resize(9, '0');
      ns += std::stoll(fraction);
    }
    return ns;
  }
  if (std::regex_search(stem, m, kNanoseconds)) {
    std::string digits = m[1].str();
    digits.resize(19, '0');  // 16-18 digits: sub-nanosecond precision was dropped
    try {
      return std::stoll(digits);
    } catch (const std::out_of_range&) {
      return 0;
    }
  }
  return 0;
}

}  // namespace percas::detail
