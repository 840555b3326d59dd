#pragma once

// RAII ownership of MuJoCo's mjModel and mjData (unique_ptr with deleters, as MuJoCo's test/fixture.h; as in
// MuJoCo's mjModel/mjData split, Model is const after load and Data is the workspace), the MuJoCo error and warning
// handlers, and per-step warning read-out.
//
//   const sim::Model model = sim::Model::FromFile("scenes/so101_follower.xml", {.gain_preset = "kp998_kv"});
//   sim::Data data(model);
//   sim::Step(model, data);
//   const sim::StepWarnings warnings = sim::TakeWarnings(data);   // MuJoCo's counters since the last call
//
// MuJoCo's types never appear in this header: mjModel and mjData are only forward-declared, and raw() hands them to
// code inside sim/ that includes <mujoco/mujoco.h> itself.
//
// Error policy. Loading reports problems through MuJoCo's error buffer; FromFile turns them into tb::Error naming
// the file and MuJoCo's message. Outside loading, a call to mju_error means a broken model or a bug in our use of
// MuJoCo (an out-of-range index, an exhausted stack): our handler prints one line to stderr and calls std::abort().
// We never throw C++ exceptions through MuJoCo's C frames. A Data handed to anything made for another Model (Step,
// Forward, Reset, the action adapters, the IK, the ghost, the contact counter) is the same kind of bug, never bad
// input, so it is one policy everywhere: checked always, and std::abort() with the file and line, as mju_error.
// Warnings (mju_warning) never stop anything: the handler
// prints one line to stderr and counts them (GlobalWarningCount()); per-step instabilities are read from mjData's
// warning counters with TakeWarnings(). Neither handler ever reads stdin or writes MUJOCO_LOG.TXT.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

struct mjModel_;
struct mjData_;

namespace tb::sim {

/// MuJoCo's actuator id, the index into ctrl; typed so no other MuJoCo index can stand in for it.
struct ActuatorId {
  int value = -1;
  friend bool operator==(ActuatorId, ActuatorId) = default;
};

/// MuJoCo's joint id, the index into the model's jnt_* arrays; typed so it is never used as a qpos or qvel index.
struct JointId {
  int value = -1;
  friend bool operator==(JointId, JointId) = default;
};

/// A joint's first entry in qpos (jnt_qposadr); typed apart from DofAddress, which differs once nq != nv.
struct QposAddress {
  int value = -1;
  friend bool operator==(QposAddress, QposAddress) = default;
};

/// A joint's first entry in qvel (jnt_dofadr); typed apart from QposAddress, which differs once nq != nv.
struct DofAddress {
  int value = -1;
  friend bool operator==(DofAddress, DofAddress) = default;
};

/// Installs teleopbench's MuJoCo error and warning handlers (see the error policy above). Idempotent and
/// thread-safe; every loader calls it, so explicit calls are only needed before using MuJoCo some other way.
void InstallMujocoHandlers();

/// Number of MuJoCo warnings (mju_warning calls) seen by our handler in this process, loads included.
std::int64_t GlobalWarningCount();

/// The text of the most recent MuJoCo warning, empty if none.
std::string LastWarningMessage();

/// Options for loading a model.
struct LoadOptions {
  /// Name of a gain preset the file declares as a custom numeric "gain_preset:<name>" holding
  /// [kp (N·m/rad), force limit (N·m), joint damping (N·m·s/rad), armature (kg·m²), frictionloss (N·m)].
  /// When set, every position actuator gets that kp and force range, and every joint driven by one gets that
  /// damping, armature and frictionloss. Empty: the gains the file compiles with.
  std::string gain_preset;
  /// Overrides the stiffness kp (N·m/rad) of every position actuator after the preset (its kv, force limit and
  /// joint terms stay): a scenario-level parameter `teleopbench tune` can search. Empty: the preset's or file's kp.
  std::optional<double> kp;
  /// Apply gain_preset only if the file declares it, else keep the file's own gains (`teleopbench run`'s default
  /// preset, which only the SO-101 scene declares); Model::gain_preset() says which. False: an undeclared preset is
  /// an error.
  bool gain_preset_if_declared = false;
};

/// An immutable MuJoCo model loaded from MJCF or URDF. Move-only.
class Model {
 public:
  /// Loads an MJCF or URDF file (MuJoCo decides by the root element) and applies `options`.
  /// @throws std::exception naming the file and MuJoCo's message if it does not load, or naming the preset and
  ///         listing the file's presets if options.gain_preset is not declared there (and must be).
  static Model FromFile(const std::string& path, const LoadOptions& options = {});

  /// Same for MJCF or URDF text held in memory; `source_name` stands for the file name in messages and must end
  /// in ".xml" or ".urdf". Files the text refers to (meshes, includes) are not available.
  static Model FromString(const std::string& xml, const std::string& source_name, const LoadOptions& options = {});

  Model(Model&&) noexcept;
  Model& operator=(Model&&) noexcept;
  ~Model();

  /// The file (or source name) the model came from.
  const std::string& source() const { return source_; }
  /// The gain preset applied at load, empty if none.
  const std::string& gain_preset() const { return gain_preset_; }
  /// A warning MuJoCo's compiler gave while loading (the model loaded anyway), empty if none.
  const std::string& load_warning() const { return load_warning_; }
  /// Identifies this model; a Data records it.
  std::uint64_t id() const { return id_; }

  /// Number of generalized positions and velocities, actuators.
  int nq() const;
  int nv() const;
  int nu() const;
  /// Physics timestep, s.
  double timestep() const;

  /// The gain presets the file declares (names after "gain_preset:").
  std::vector<std::string> GainPresetNames() const;
  /// The keyframes' names, in the file's order.
  std::vector<std::string> KeyframeNames() const;
  /// The position of hinge or slide joint `joint` in keyframe `key`; nullopt if either does not exist.
  std::optional<double> KeyframeJointPosition(std::string_view key, std::string_view joint) const;

  /// The joints' names, in the model's order.
  std::vector<std::string> JointNames() const;
  /// Where hinge or slide joint `joint` sits in qpos; nullopt if there is no such joint (or it is a ball or free
  /// joint, which take more than one entry).
  std::optional<QposAddress> JointQposAddress(std::string_view joint) const;

  /// Id of the named MuJoCo object, or none. `type` is one of "body", "joint", "site", "actuator", "camera",
  /// "geom", "key". @throws std::exception for another type.
  std::optional<int> FindId(std::string_view type, std::string_view name) const;
  /// The names of every object of `type` (as FindId), in id order, for messages. @throws std::exception as FindId.
  std::vector<std::string> Names(std::string_view type) const;

  /// The MuJoCo model, for code inside sim/ that includes <mujoco/mujoco.h>. Never null.
  const mjModel_* raw() const { return model_.get(); }

 private:
  struct Deleter {
    void operator()(mjModel_* model) const;
  };
  Model(std::unique_ptr<mjModel_, Deleter> model, std::string source, std::string load_warning);
  void ApplyLoadOptions(const LoadOptions& options);
  void ApplyGainPreset(const std::string& name);
  void ApplyKp(double kp);

  std::unique_ptr<mjModel_, Deleter> model_;
  std::string source_;
  std::string gain_preset_;
  std::string load_warning_;
  std::uint64_t id_ = 0;
};

/// The simulation state and workspace (MuJoCo mjData) for one Model. Move-only; made once, never reallocated.
class Data {
 public:
  /// Allocates MuJoCo's data for `model` (positions at qpos0, time 0) and runs mj_forward so derived quantities
  /// (poses, site frames) are valid before the first step.
  explicit Data(const Model& model);

  Data(Data&&) noexcept;
  Data& operator=(Data&&) noexcept;
  ~Data();

  /// The id() of the model this data was made for.
  std::uint64_t model_id() const { return model_id_; }

  /// Simulation time, s.
  double time() const;
  /// Generalized positions (nq x 1) and velocities (nv x 1), MuJoCo's qpos and qvel.
  std::span<double> qpos();
  std::span<const double> qpos() const;
  std::span<double> qvel();
  std::span<const double> qvel() const;
  /// Actuator controls (nu x 1), MuJoCo's ctrl; for a position actuator the target position (rad or m).
  std::span<double> ctrl();
  std::span<const double> ctrl() const;

  /// One element of qpos, qvel or ctrl by typed index. Do not allocate.
  /// @pre the index is in range for this data's model (checked; aborts otherwise: an id from another model or an
  ///      unset id is an internal bug, the same policy as a Data of another Model).
  double& qpos(QposAddress address);
  double qpos(QposAddress address) const;
  double& qvel(DofAddress address);
  double qvel(DofAddress address) const;
  double& ctrl(ActuatorId actuator);
  double ctrl(ActuatorId actuator) const;

  /// The MuJoCo data, for code inside sim/ that includes <mujoco/mujoco.h>. Never null.
  mjData_* raw() { return data_.get(); }
  const mjData_* raw() const { return data_.get(); }

 private:
  struct Deleter {
    void operator()(mjData_* data) const;
  };
  std::unique_ptr<mjData_, Deleter> data_;
  std::uint64_t model_id_ = 0;
  int nq_ = 0;
  int nv_ = 0;
  int nu_ = 0;
};

/// Advances the simulation by one timestep (mj_step). Does not allocate.
/// @pre `data` was made for `model` (checked; aborts otherwise: an internal invariant).
void Step(const Model& model, Data& data);

/// Recomputes positions-dependent quantities (mj_forward) after qpos/qvel/ctrl were written directly.
void Forward(const Model& model, Data& data);

/// Resets `data` to the model's initial state (mj_resetData), or to a keyframe.
/// @throws std::exception listing the model's keyframes if `keyframe` is not one of them.
void Reset(const Model& model, Data& data, std::string_view keyframe = {});

/// Number of MuJoCo warning kinds (mjNWARNING in MuJoCo 2.2.2).
inline constexpr std::size_t kNumWarningKinds = 8;

/// MuJoCo's per-step warnings (mjData::warning counters): how often each kind was raised since the last
/// TakeWarnings. Kinds in MuJoCo's order: inertia, contactfull, cnstrfull, vgeomfull, badqpos, badqvel, badqacc,
/// badctrl.
struct StepWarnings {
  std::array<int, kNumWarningKinds> counts{};

  int total() const;
  bool any() const { return total() > 0; }
  /// MuJoCo's name of warning kind `kind` ("badqacc", ...); "unknown" when out of range.
  static std::string_view KindName(std::size_t kind);
  /// "badqacc x3, contactfull x1", or "none". Allocates: for reports, not the per-tick path.
  std::string ToString() const;
};

/// Reads and clears MuJoCo's warning counters in `data`. Does not allocate; call after each step or tick.
StepWarnings TakeWarnings(Data& data);

/// MuJoCo's library version as mj_version() reports it (222 for 2.2.2).
int MujocoVersion();

}  // namespace tb::sim
