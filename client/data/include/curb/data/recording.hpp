// Recordings of real traffic: NGSIM trajectory files (18 columns, feet) and CommonRoad 2020a
// scenarios, both loaded into one Recording in SI units with the footprint centre as position.
//
// NGSIM text (trajectories-*.txt of the original release, or the us101_crwin_*.csv here):
//  * 18 columns Vehicle_ID, Frame_ID, Total_Frames, Global_Time, Local_X, Local_Y, Global_X,
//    Global_Y, v_Length, v_Width, v_Class, v_Vel, v_Acc, Lane_ID, Preceding, Following,
//    Space_Headway, Time_Headway; comma- or whitespace-separated (the separator of the first
//    line is used throughout); an optional header row with exactly these names
//    (case-insensitive); blank lines are ignored.
//  * Units: feet, ft/s, ft/s^2 -> metres. 10 Hz: dt = 0.1 s; Global_Time (ms) must advance by
//    100 ms per Frame_ID within every vehicle.
//  * Recording frame: x = Local_Y (forward), y = -Local_X (left positive), metres: a straight
//    road whose reference line is the left edge of lane 1 (Local_X = 0), starting at
//    Local_Y = 0, so a sample's Frenet (s, d) equals its centre's (x, y).
//  * NGSIM positions are the FRONT centre; samples hold the footprint centre:
//    centre = front - length/2 * (cos yaw, sin yaw).
//  * No heading in NGSIM: yaw is the direction of the smoothed motion (centred moving
//    average of the front positions, LoadOptions::smoothing_half_window frames), taken as
//    the displacement across the smallest centred window of at least +-half_window frames
//    (at most +-3 s) in which the vehicle moves 3 m. Where it moves less (near-zero speed)
//    the last valid heading is kept (before the first valid one: the first valid one; a
//    vehicle that never moves gets 0 = the road direction of this frame).
//  * speed = smoothed v_Vel; velocity = speed along yaw. accel is recomputed as the central
//    difference of the smoothed speed, because v_Acc is clipped at +-11.2 ft/s^2 in the
//    original data (v_Acc is only validated, not used).
//  * Repeated Vehicle_IDs: the original files reuse ids. A vehicle's rows are split into
//    separate tracks at frame gaps and where v_Length, v_Width or Total_Frames change. The
//    first track keeps the id; the k-th later one gets id + k * kReusedIdStride (see
//    Track::source_vehicle_id). Within a vehicle, rows must have strictly increasing
//    Frame_ID in file order (equal = duplicate row error, decreasing = non-monotonic error).
//  * Road model (straight lanes from per-Lane_ID statistics of the lateral position of the
//    footprint centres): lane k's centre is the median lateral offset of its samples;
//    dividers lie midway between adjacent centres; the left edge is Local_X = 0 (NGSIM
//    measures Local_X from the left edge); the right edge mirrors the last divider about the
//    last lane centre. Main lanes 1..5 span the whole recording (a main lane without samples
//    between observed ones is interpolated); the auxiliary lane 6, if present, spans the s
//    range of its samples (it begins or ends within many windows). Lanes 7 (on-ramp) and 8
//    (off-ramp) are short merge/diverge pieces whose lateral position changes along the road:
//    they are not modelled as lanes (no straight-lane estimate fits them); their samples keep
//    lane_id 7/8 and lie at or beyond the right edge. Dividers are dashed.
//
// CommonRoad 2020a XML (root <commonRoad commonRoadVersion="2020a" timeStepSize=...>):
//  * lanelets with leftBound/rightBound points (and lineMarking), adjacentLeft/adjacentRight
//    (drivingDir), predecessor/successor; dynamicObstacle with type, rectangle shape, an
//    initialState and trajectory states (time exact, position point, orientation exact,
//    velocity exact, optional acceleration exact: derived from the velocity when absent).
//    Every other element (planningProblem aside) is ignored.
//  * Positions are footprint centres already; velocity = velocity along orientation.
//  * Lane ids: 1 + same-direction adjacentLeft hops. A lanelet without same-direction
//    neighbours is a merge piece (7: has successors, no predecessors), a diverge piece
//    (8: predecessors, no successors), else 0 (unknown). (If no lanelet has neighbours at
//    all, the road is single-lane and every lanelet is lane 1.) This is the numbering of the
//    Lane_ID column of the bundled CSVs.
//  * Road: reference line = left bound of lane 1 chained along successors (the frame of the
//    CSVs' Local_X/Local_Y); one Lane per chain of same-id lanelets (an aux lane may exist for
//    part of the window only); dividers = right bounds of lanelets with a same-direction
//    right neighbour (chained, with their lineMarking) plus both bounds of merge/diverge
//    pieces; road edges = envelope of the contiguous carriageway: at every metre of s, from
//    lane 1 rightwards through lanelets whose bounds touch (0.3 m tolerance). A merge or
//    diverge piece separated from the main lanes by a gore is therefore outside the edges
//    where it is separated and part of the carriageway where it touches.
//  * Each sample's lane_id is the lane whose bounds contain its centre (nearest centre
//    otherwise).
//
// Missing vehicles (see data/ngsim/README.md, "Data quirks"): CommonRoad kept only the
// vehicles present at the first time step, so late entrants from upstream are missing, and
// one real vehicle per window (the planning-problem "ego") was removed. Recording::missing_ego
// exposes that vehicle's state at frame 0 (from the XML's planningProblem, or for NGSIM text
// from windows.csv beside the file) so that consumers can mask it; MissingEgoAt extrapolates it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/road/road_model.hpp"

namespace curb {

/// Id offset for later tracks of a reused NGSIM Vehicle_ID (at least 1,000,000, and a power
/// of ten larger than every Vehicle_ID of the file).
inline constexpr std::int64_t kReusedIdStride = 1'000'000;

/// One sample of a track, SI units, in the recording's frame.
struct TrackSample {
  int frame = 0;                    ///< Frame index within the recording (0-based).
  Vec2 center_m = Vec2::Zero();     ///< Footprint centre (NGSIM's front centre is converted).
  double yaw_rad = 0.0;             ///< Heading (derived from smoothed motion for NGSIM).
  Vec2 velocity_mps = Vec2::Zero();
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;
  int lane_id = 0;                  ///< NGSIM Lane_ID convention (1 = leftmost), 0 if unknown.
  double s_m = 0.0;                 ///< Frenet s of the centre on Recording::road.
  double d_m = 0.0;                 ///< Frenet d of the centre on Recording::road (left +).
};

/// A vehicle track: contiguous frames of one vehicle.
struct Track {
  std::int64_t vehicle_id = 0;        ///< Unique within the recording.
  std::int64_t source_vehicle_id = 0; ///< Vehicle_ID / obstacle id in the file (may repeat).
  double length_m = 0.0;
  double width_m = 0.0;
  ObjectClass object_class = ObjectClass::kCar;
  std::vector<TrackSample> samples;  ///< Sorted by frame, no gaps.

  int first_frame() const { return samples.empty() ? 0 : samples.front().frame; }
  int last_frame() const { return samples.empty() ? -1 : samples.back().frame; }
  /// The sample at `frame`, or nullptr when the track has none.
  const TrackSample* At(int frame) const;
};

/// The vehicle removed from a window (CommonRoad's planning-problem ego), at frame 0.
struct MissingVehicle {
  Vec2 center_m = Vec2::Zero();  ///< Footprint centre at frame 0 (NGSIM: assuming 4.8 m length).
  double yaw_rad = 0.0;
  double speed_mps = 0.0;
  double length_m = 4.8;         ///< Not recorded: the typical car length assumed by the data set.
  double width_m = 1.8;          ///< Not recorded: a typical car width.
  int lane_id = 0;
  std::string source;            ///< Where it came from: "planningProblem" or "windows.csv".
};

/// Data format of a recording.
enum class RecordingFormat : std::uint8_t { kNgsimText = 0, kCommonRoadXml = 1 };

/// A whole recording window with its road.
struct Recording {
  std::string source_path;   ///< File it was loaded from.
  std::string window_name;   ///< Stem of the file name, e.g. "us101_crwin_02"; the split key.
  RecordingFormat format = RecordingFormat::kNgsimText;
  double dt_s = 0.1;         ///< Time between frames.
  int num_frames = 0;        ///< Frames 0..num_frames-1.
  int first_file_frame = 0;  ///< Frame_ID (NGSIM) or time step (CommonRoad) of frame 0.
  std::size_t num_rows = 0;  ///< Rows (NGSIM) or obstacle states (CommonRoad) read.
  std::vector<Track> tracks; ///< Sorted by vehicle_id.
  RoadModel road;
  std::optional<MissingVehicle> missing_ego;  ///< See the file comment; nullopt if unknown.

  /// The track of `vehicle_id`, or nullptr.
  const Track* FindTrack(std::int64_t vehicle_id) const;
  /// The agent state of a track at a frame, in the recording's frame (future left empty).
  AgentState StateAt(const Track& track, const TrackSample& sample) const;
};

/// Options for loading.
struct LoadOptions {
  /// Half-width of the centred moving-average window used to smooth NGSIM positions before
  /// differentiating them for heading and velocity, frames (0..50).
  int smoothing_half_window = 2;
  /// Speed limit written into the road model (neither format carries one): US-101's posted
  /// 65 mph.
  double speed_limit_mps = 65.0 * 0.44704;
  /// For NGSIM text: read the missing ego from windows.csv in the same directory, if that
  /// file exists and has a row for this file (a malformed windows.csv is an error).
  bool read_windows_index = true;
};

/// Loads a recording; the format is chosen by content: CommonRoad XML (root <commonRoad>) or
/// NGSIM text (comma- or whitespace-separated, optional header). Errors name the file, line
/// and field (kInvalidArgument), or the file (kNotFound) when it cannot be opened. A file with
/// any malformed row, field or element is rejected as a whole.
Result<Recording> LoadRecording(const std::string& path, const LoadOptions& options = {});

/// As LoadRecording, from the file's content; `path` names it in errors and gives the
/// window name (and the directory searched for windows.csv).
Result<Recording> LoadRecordingFromString(const std::string& content, const std::string& path,
                                          const LoadOptions& options = {});

/// The missing ego at `frame`, extrapolated from frame 0 at constant speed along the road
/// (constant Frenet d); nullopt when the recording has none. An estimate for masking only:
/// its real trajectory is unknown.
std::optional<AgentState> MissingEgoAt(const Recording& recording, int frame);

/// One row of windows.csv (the index of the bundled windows).
struct WindowInfo {
  std::string file;         ///< e.g. "us101_crwin_02.csv"
  std::string source_xml;   ///< e.g. "USA_US101-2_1_T-1.xml"
  std::string source_blob;
  int rows = 0;
  int vehicles = 0;
  std::int64_t vehicle_id_min = 0;
  std::int64_t vehicle_id_max = 0;
  int frame_min = 0;
  int frame_max = 0;
  double duration_s = 0.0;
  double veh_per_frame_mean = 0.0;
  int veh_at_frame1 = 0;
  int veh_at_last_frame = 0;
  int missing_ego_lane_id = 0;
  double missing_ego_local_x_ft = 0.0;
  double missing_ego_local_y_ft = 0.0;
  double missing_ego_speed_ftps = 0.0;
};

/// Reads windows.csv (header + one row per window). Errors name the file, line and column.
Result<std::vector<WindowInfo>> LoadWindowsIndex(const std::string& path);

}  // namespace curb
