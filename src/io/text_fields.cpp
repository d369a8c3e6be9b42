// The one number and field reader (tagnav/io/text_fields.hpp).
#include "tagnav/io/text_fields.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <system_error>

namespace tagnav::io::text {

namespace {
constexpr std::size_t kQuoteMaxChars =
    40;  // enough to recognise a field, short enough for one line

// Drops one leading '+' (from_chars does not accept it) unless a sign follows.
std::string_view drop_plus(std::string_view text) noexcept {
  if (text.size() > 1 && text.front() == '+' && text[1] != '-' && text[1] != '+') {
    text.remove_prefix(1);
  }
  return text;
}

template <class Int>
NumberStatus parse_integer(std::string_view text, Int& out) noexcept {
  text = drop_plus(trim(text));
  if (text.empty()) return NumberStatus::kEmpty;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  if (ec == std::errc::result_out_of_range) return NumberStatus::kOutOfRange;
  if (ec != std::errc() || ptr != end) return NumberStatus::kBad;
  return NumberStatus::kOk;
}
}  // namespace

NumberStatus parse_double(std::string_view text, double& out) noexcept {
  text = drop_plus(trim(text));
  if (text.empty()) return NumberStatus::kEmpty;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) return NumberStatus::kOutOfRange;
  if (ec != std::errc() || ptr != end) return NumberStatus::kBad;
  if (!std::isfinite(out)) return NumberStatus::kNonFinite;
  return NumberStatus::kOk;
}

NumberStatus parse_int(std::string_view text, std::int64_t& out) noexcept {
  return parse_integer(text, out);
}

NumberStatus parse_uint(std::string_view text, std::uint64_t& out) noexcept {
  // from_chars on an unsigned type rejects '-', which is what we want ("bad number").
  return parse_integer(text, out);
}

void append_double(std::string& out, double value) {
  std::array<char, 32> buffer{};  // shortest round-trip repr of a double is <= 24 chars
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

void append_int(std::string& out, std::int64_t value) {
  std::array<char, 24> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

void append_uint(std::string& out, std::uint64_t value) {
  std::array<char, 24> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

std::string format_double(double value) {
  std::string text;
  append_double(text, value);
  return text;
}

std::string quote(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  std::size_t shown = 0;
  for (const char c : text) {
    if (shown == kQuoteMaxChars) {
      out += "...";
      break;
    }
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte < 0x7f && c != '\'' && c != '\\') {
      out += c;
    } else {
      out += "\\x";
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    }
    ++shown;
  }
  out += '\'';
  return out;
}

}  // namespace tagnav::io::text
