#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace assemble::contact {

/// Default gripper lengths as fractions of the reference length (ContactPlanner uses the assembly
/// diagonal D): a parallel-jaw hand of roughly a Franka hand's proportions next to a 20-cm object.
/// Every real assembly here spans 5 cm to 70 cm, so the hand scales with the scene it works in.
inline constexpr double kDefaultMaxOpening = 0.5;    ///< widest pad-to-pad distance
inline constexpr double kDefaultMinOpening = 0.005;  ///< narrowest pad-to-pad distance
inline constexpr double kDefaultPadWidth = 0.05;     ///< pad (and finger) width, across the jaw
inline constexpr double kDefaultPadHeight = 0.05;    ///< pad extent along the approach
inline constexpr double kDefaultFingerThickness = 0.015;  ///< finger extent along the closing axis
inline constexpr double kDefaultFingerLength = 0.25;      ///< palm to fingertip
inline constexpr double kDefaultPalmThickness = 0.04;     ///< palm extent along the approach
inline constexpr double kDefaultStandoff = 2e-4;          ///< gap kept between a pad and the part
inline constexpr double kDefaultPusherRadius = 0.005;     ///< radius of the cylindrical pusher
inline constexpr double kDefaultPusherLength = 0.2;       ///< its length behind the push point

/// What the user may set about the gripper (and the pusher used when no grasp works). Lengths are
/// in the assembly's units; an unset length defaults to its k* fraction above times the reference
/// length. Read overrides from JSON with ParseGripperJson / LoadGripperFile.
struct GripperParams {
  std::optional<double> max_opening;
  std::optional<double> min_opening;
  std::optional<double> pad_width;
  std::optional<double> pad_height;
  std::optional<double> finger_thickness;
  std::optional<double> finger_length;
  std::optional<double> palm_thickness;
  std::optional<double> standoff;
  /// Radius a of the soft-finger contact patch (default pad_width / 4). The torsional friction
  /// limit of a uniformly pressed disc, |τ_n| ≤ (2/3) μ a f_n, sets the soft-finger coefficient.
  std::optional<double> contact_patch_radius;
  std::optional<double> pusher_radius;
  std::optional<double> pusher_length;
  /// Approach directions tried per antipodal pair, evenly spaced about the closing axis.
  int approach_directions = 8;
  /// Try first the approaches whose palm is highest (fingers pointing down along -up at the start
  /// of the motion); false: in angle order.
  bool prefer_from_above = true;
  double mu = 0.2;     ///< Coulomb friction coefficient (the paper's value)
  int cone_edges = 8;  ///< edges of the pyramid that discretises each friction cone
  bool operator==(const GripperParams&) const = default;
};

/// A gripper with every length resolved, in the assembly's units. Geometry (see GripperBoxes):
/// two box fingers of finger_thickness × pad_width × finger_length whose tips hold pad_height-tall
/// pads centred on the contacts, joined by a palm box (max_opening + 2·finger_thickness wide,
/// pad_width deep, palm_thickness tall) at the fingers' base.
struct Gripper {
  double max_opening = 0;
  double min_opening = 0;
  double pad_width = 0;
  double pad_height = 0;
  double finger_thickness = 0;
  double finger_length = 0;
  double palm_thickness = 0;
  double standoff = 0;
  double contact_patch_radius = 0;
  double pusher_radius = 0;
  double pusher_length = 0;
  int approach_directions = 8;
  bool prefer_from_above = true;
  double mu = 0.2;
  int cone_edges = 8;
  /// The soft-finger coefficient γ in |τ_n| ≤ γ f_n: (2/3) μ a for a uniformly pressed patch of
  /// radius a (a length).
  double torsional_coefficient() const { return 2.0 / 3.0 * mu * contact_patch_radius; }
  bool operator==(const Gripper&) const = default;
};

/// Fills every unset length from the defaults times `reference_length` (> 0) and checks the
/// result: lengths positive (min opening ≥ 0), min opening < max opening, finger length above the
/// pad height, μ ≥ 0, at least 3 cone edges and 1 approach direction. Throws InputError naming
/// the offending field and value.
Gripper ResolveGripper(const GripperParams& params, double reference_length);

/// Overrides from a JSON object (every field optional): "max_opening", "min_opening",
/// "pad_width", "pad_height", "finger_thickness", "finger_length", "palm_thickness", "standoff",
/// "contact_patch_radius", "pusher_radius", "pusher_length" (numbers, assembly units),
/// "approach_directions", "cone_edges" (integers), "prefer_from_above" (bool), "mu" (number).
/// Fields not given keep their value in `base`. Throws InputError "`source`: …" on malformed
/// JSON, an unknown field, a wrong type or a value out of range.
GripperParams ParseGripperJson(const std::string& text, const std::string& source,
                               GripperParams base = {});
/// ParseGripperJson on a file's contents; InputError when it cannot be read.
GripperParams LoadGripperFile(const std::filesystem::path& path, GripperParams base = {});

}  // namespace assemble::contact
