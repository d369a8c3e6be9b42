#pragma once
/// \file
/// The tag identifier. It lives in `site` (the tag database's key) so that `io`'s records and
/// `site`'s database share it while headers keep the module direction of
/// docs/architecture.md (site before io): io includes site, never the reverse.

#include <cstdint>

namespace tagnav::site {

/// A tag identifier: a non-negative integer as printed in tags.csv / rfid.csv.
using TagId = std::uint64_t;

}  // namespace tagnav::site
