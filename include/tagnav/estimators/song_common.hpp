#pragma once
/// \file
/// Everything the Song et al. methods share (S §4–§6; docs/methods/{multilateration,rfid-ekf,
/// fusion-ekf,fukf,dr}.md), one concept per header:
/// - song_motion_model.hpp: the 5-state motion model of S eq. (16), inline;
/// - song_measurements.hpp: the range / wheel / compass / GNSS measurement models of
///   S eq. (14), (17), (19)–(20), inline;
/// - song_multilateration.hpp: multilateration (S eq. 38);
/// - song_ranging.hpp: RSSI -> range conversion and radio ranges;
/// - song_options.hpp / song_option_reader.hpp: the shared options and the strict YAML reader;
/// - song_driver.hpp: the Song methods on the one event pipeline (event_pipeline.hpp).

#include "tagnav/estimators/event_pipeline.hpp"
#include "tagnav/estimators/song_driver.hpp"
#include "tagnav/estimators/song_measurements.hpp"
#include "tagnav/estimators/song_motion_model.hpp"
#include "tagnav/estimators/song_multilateration.hpp"
#include "tagnav/estimators/song_option_reader.hpp"
#include "tagnav/estimators/song_options.hpp"
#include "tagnav/estimators/song_ranging.hpp"

namespace tagnav::estimators::song {

/// The pipeline's input checks (event_pipeline.hpp), under the name `tight` uses.
using estimators::input_rejection;

}  // namespace tagnav::estimators::song
