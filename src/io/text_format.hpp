#pragma once
// Internal to tagnav_io: the names the io sources use for the library's one number and field
// reader (tagnav/io/text_fields.hpp) and its deterministic number printing (byte-identical
// output of the writer).

#include "tagnav/io/text_fields.hpp"

namespace tagnav::io::detail {

using text::append_double;
using text::append_int;
using text::append_uint;
using text::format_double;
using text::NumberStatus;
using text::parse_double;
using text::parse_int;
using text::parse_uint;
using text::quote;
using text::trim;

}  // namespace tagnav::io::detail
