#pragma once
// What an operator's input device says, whatever the device: 6-axis motion and buttons, as
// spacenavd reports them. The SpaceMouse bridge (operator_bridge/), the keyboard and a replayed
// recording all produce these events; the operator agent (operator.hpp) maps them onto DOFs.

#include <array>
#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace dmu {

enum class InputKind : std::uint8_t {
  Motion,   // axes hold the device's deflection
  Press,    // button pressed
  Release,  // button released
};

// Axes in spacenavd's order and units: translation tx ty tz, rotation rx ry rz, integers of
// about ±350 at full deflection for a 3Dconnexion SpaceMouse. spacenavd's frame: x right,
// y up, z toward the user.
inline constexpr double kFullDeflection = 350.0;
// What a recording may hold: far beyond any device, small enough that sums of squares of axes
// and weights stay finite.
inline constexpr double kMaxAxisValue = 1e6;

struct InputEvent {
  InputKind kind = InputKind::Motion;
  std::array<double, 6> axes{};  // Motion only
  int button = 0;                // Press and Release only
  friend bool operator==(const InputEvent&, const InputEvent&) = default;
};

// A line of an input recording: the event, the state tick at which the operator agent first
// used it, and the seconds since the recording began.
struct RecordedEvent {
  std::uint64_t tick = 0;
  double time = 0.0;
  InputEvent event;
  friend bool operator==(const RecordedEvent&, const RecordedEvent&) = default;
};

// A recording that cannot be read: the message names the file, the line and what is wrong.
class InputFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The recording format, one event a line ('#' starts a comment):
//   TICK TIME motion TX TY TZ RX RY RZ
//   TICK TIME press BUTTON
//   TICK TIME release BUTTON
// Ticks never decrease, times never decrease, values are finite. Throws InputFileError.
std::vector<RecordedEvent> parse_recording(std::istream& in, const std::string& source);
std::vector<RecordedEvent> load_recording(const std::string& path);
// Writes one line (with its newline); times with millisecond resolution, axes as integers
// when they are.
void write_recorded_event(std::ostream& out, const RecordedEvent& e);
// The header line a recording starts with.
void write_recording_header(std::ostream& out);

}  // namespace dmu
