// Synthetic controls: the waveforms of the paper's Fig. 6 and label strips.
#pragma once

#include <string>
#include <vector>

#include "mamm/control/sequence.hpp"

namespace mamm::control {

enum class WaveShape { Sine, Square, Triangle };

/// "sine", "square" or "triangle"; throws std::invalid_argument otherwise.
WaveShape parse_wave_shape(const std::string& name);

struct WaveSpec {
  WaveShape shape = WaveShape::Sine;  ///< Default: sine.
  /// Frequencies in Hz, > 0: the duration is split into equal parts, one per frequency, with the
  /// phase continuous across the changes (a sine whose frequency changes). Default: {0.5}.
  std::vector<double> frequencies = {0.5};
  double seconds = 10.0;   ///< duration, > 0. Default: 10.
  double fps = 30.0;       ///< sample rate, > 0. Default: 30.
  double amplitude = 1.0;  ///< peak deviation from the centre. Default: 1.
  /// The centre alternates between +center_alternate and -center_alternate every center_period
  /// seconds (a sine whose centre alternates); 0 keeps it at 0. Default: 0.
  double center_alternate = 0.0;
  double center_period = 2.0;  ///< seconds between centre flips, > 0. Default: 2.

  /// Empty when valid, else a message naming each bad member.
  std::string validate() const;
};

/// round(seconds · fps) + 1 samples of the wave (kind "wave", one dimension).
Sequence make_wave(const WaveSpec& spec);

/// JSON {"fps": F, "values": [...]} of a one-dimensional sequence, every value in shortest
/// round-trip form (what load_wave reads back exactly).
std::string wave_json(const Sequence& wave);

/// The labels text ("walk:60 jump:30 ...", counts in frames) of a one-hot label sequence.
std::string labels_text(const Sequence& labels);

}  // namespace mamm::control
