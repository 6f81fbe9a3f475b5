#pragma once
// Text helpers the readers share: what may be printed of untrusted bytes, and
// nlohmann's parse errors in words.

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace hitchpilot::io::detail {

// ASCII control characters: C0 and DEL.
inline bool is_control(char c) { return static_cast<unsigned char>(c) < 0x20 || c == '\x7f'; }
inline bool has_control_character(std::string_view s) { return std::any_of(s.begin(), s.end(), is_control); }

// Bytes that must not reach a terminal as they are (control characters, and
// anything not ASCII in text that was never checked to be UTF-8) as \xNN.
inline std::string printable(std::string_view s, bool keep_utf8) {
  std::string out;
  for (const char c : s) {
    const auto b = static_cast<unsigned char>(c);
    if (is_control(c) || (!keep_utf8 && b >= 0x80)) {
      constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[b >> 4];
      out += kHex[b & 0xf];
    } else {
      out += c;
    }
  }
  return out;
}

// "FILE: FIELD: reason", the form of every refusal of an input file; the
// file and field (a key is the file's text) printable.
inline std::string file_field_message(std::string_view file, std::string_view field, std::string_view reason) {
  return printable(file, /*keep_utf8=*/true) + ": " + printable(field, true) + ": " + std::string(reason);
}

// The position and the reason, without nlohmann's "[json.exception.parse_error.101] "
// tag (the library's error number means nothing to a user); printable, since
// the message quotes the bytes last read.
inline std::string parse_error_reason(const nlohmann::json::parse_error& e) {
  std::string why = e.what();
  if (const auto close = why.find("] "); why.rfind("[json.exception", 0) == 0 && close != std::string::npos)
    why = why.substr(close + 2);
  return printable(why, false);
}

/// Appends `s` as one RFC 4180 field: as it is when it can be, else quoted
/// with its quotes doubled (a comma, quote, line break or other control
/// character in it, or a space at either end, which some readers trim).
inline void append_csv_field(std::string& out, std::string_view s) {
  const bool plain = std::none_of(s.begin(), s.end(), [](char c) { return c == ',' || c == '"' || is_control(c); });
  if (plain && (s.empty() || (s.front() != ' ' && s.back() != ' '))) {
    out += s;
    return;
  }
  out += '"';
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

}  // namespace hitchpilot::io::detail
