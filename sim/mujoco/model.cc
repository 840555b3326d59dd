#include "sim/mujoco/model.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <utility>

#include <mujoco/mujoco.h>

#include "retarget/core/error.h"
#include "retarget/core/read_file.h"
#include "sim/mujoco/position_actuator.h"

namespace tb::sim {
namespace {

static_assert(kNumWarningKinds == static_cast<std::size_t>(mjNWARNING), "MuJoCo's warning kinds changed");

constexpr const char* kGainPresetPrefix = "gain_preset:";
// kp, force limit, damping, armature, frictionloss, and optionally kv: a velocity gain inside the actuator (its
// affine bias -kv * velocity), so the damping it adds is limited by the force range like the servo's own.
constexpr int kGainPresetSize = 5;
constexpr int kGainPresetSizeWithKv = 6;

// Serializes loads: MuJoCo's compiler swaps the global error/warning handlers while it runs.
std::mutex& LoadMutex() {
  static std::mutex mutex;
  return mutex;
}

std::atomic<std::int64_t> g_warning_count{0};
std::atomic<std::uint64_t> g_next_model_id{1};

// The last warning text; a fixed buffer so the handler never allocates.
std::mutex g_warning_text_mutex;
char g_last_warning[512] = "";

void FatalError(const char* message) {
  // mju_error must not return, and unwinding through MuJoCo's C frames is not something we rely on.
  std::fprintf(stderr, "teleopbench: fatal MuJoCo error: %s\n", message);
  std::fflush(stderr);
  std::abort();
}

void Warning(const char* message) {
  g_warning_count.fetch_add(1);
  {
    const std::lock_guard<std::mutex> lock(g_warning_text_mutex);
    std::snprintf(g_last_warning, sizeof(g_last_warning), "%s", message);
  }
  std::fprintf(stderr, "teleopbench: MuJoCo warning: %s\n", message);
}

int ObjectType(std::string_view type) {
  if (type == "body") return mjOBJ_BODY;
  if (type == "joint") return mjOBJ_JOINT;
  if (type == "site") return mjOBJ_SITE;
  if (type == "actuator") return mjOBJ_ACTUATOR;
  if (type == "camera") return mjOBJ_CAMERA;
  if (type == "geom") return mjOBJ_GEOM;
  if (type == "key") return mjOBJ_KEY;
  TB_THROW("sim::Model::FindId(): unknown object type '", type,
           "'; expected one of [body, joint, site, actuator, camera, geom, key]");
}

std::string Basename(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// MuJoCo's compiler messages span lines ("XML Error: ...\n\nElement 'x', line 3\n"): joined into one, so that every
// error stays one line, with the element and its line number in it.
std::string OneLine(const char* message) {
  std::string out;
  bool pending_break = false;
  for (const char* c = message; *c != '\0'; ++c) {
    if (*c == '\n' || *c == '\r') {
      pending_break = !out.empty();
      continue;
    }
    if (pending_break) out += "; ";
    pending_break = false;
    out += *c;
  }
  return out;
}

}  // namespace

void InstallMujocoHandlers() {
  // Plain pointer stores; doing them under the load mutex keeps them from racing a compiler that swaps them.
  const std::lock_guard<std::mutex> lock(LoadMutex());
  mju_user_error = FatalError;
  mju_user_warning = Warning;
}

std::int64_t GlobalWarningCount() { return g_warning_count.load(); }

std::string LastWarningMessage() {
  const std::lock_guard<std::mutex> lock(g_warning_text_mutex);
  return std::string(g_last_warning);
}

void Model::Deleter::operator()(mjModel_* model) const { mj_deleteModel(model); }
void Data::Deleter::operator()(mjData_* data) const { mj_deleteData(data); }

Model::Model(std::unique_ptr<mjModel_, Deleter> model, std::string source, std::string load_warning)
    : model_(std::move(model)),
      source_(std::move(source)),
      load_warning_(std::move(load_warning)),
      id_(g_next_model_id.fetch_add(1)) {}

Model::Model(Model&&) noexcept = default;
Model& Model::operator=(Model&&) noexcept = default;
Model::~Model() = default;

Model Model::FromFile(const std::string& path, const LoadOptions& options) {
  InstallMujocoHandlers();
  CheckRegularFile(path, kMaxConfigFileBytes, "sim::Model::FromFile()", "scene");
  char error[1024] = "";
  mjModel* raw = nullptr;
  {
    const std::lock_guard<std::mutex> lock(LoadMutex());
    raw = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  }
  TB_THROW_UNLESS(raw != nullptr, "sim::Model::FromFile(): MuJoCo cannot load '", path, "': ", OneLine(error));
  Model model(std::unique_ptr<mjModel_, Deleter>(raw), path, OneLine(error));
  model.ApplyLoadOptions(options);
  return model;
}

Model Model::FromString(const std::string& xml, const std::string& source_name, const LoadOptions& options) {
  InstallMujocoHandlers();
  const std::string name = Basename(source_name);
  TB_THROW_UNLESS(!name.empty() && name.size() < mjMAXVFSNAME, "sim::Model::FromString(): bad source name '",
                  source_name, "'");
  // mjVFS holds fixed arrays of 2000 names (about 2 MB): keep it off the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  TB_THROW_UNLESS(mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(xml.size())) == 0,
                  "sim::Model::FromString(): cannot make an in-memory file for '", source_name, "'");
  const int index = mj_findFileVFS(vfs.get(), name.c_str());
  TB_DEMAND(index >= 0);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());

  char error[1024] = "";
  mjModel* raw = nullptr;
  {
    const std::lock_guard<std::mutex> lock(LoadMutex());
    raw = mj_loadXML(name.c_str(), vfs.get(), error, sizeof(error));
  }
  mj_deleteVFS(vfs.get());
  TB_THROW_UNLESS(raw != nullptr, "sim::Model::FromString(): MuJoCo cannot load '", source_name, "': ",
                  OneLine(error));
  Model model(std::unique_ptr<mjModel_, Deleter>(raw), source_name, OneLine(error));
  model.ApplyLoadOptions(options);
  return model;
}

std::vector<std::string> Model::GainPresetNames() const {
  std::vector<std::string> names;
  const mjModel* m = model_.get();
  const std::size_t prefix = std::strlen(kGainPresetPrefix);
  for (int i = 0; i < m->nnumeric; ++i) {
    const std::string name = m->names + m->name_numericadr[i];
    if (name.compare(0, prefix, kGainPresetPrefix) == 0) names.push_back(name.substr(prefix));
  }
  return names;
}

std::vector<std::string> Model::KeyframeNames() const {
  const mjModel* m = model_.get();
  std::vector<std::string> names;
  for (int k = 0; k < m->nkey; ++k) names.emplace_back(m->names + m->name_keyadr[k]);
  return names;
}

std::optional<double> Model::KeyframeJointPosition(std::string_view key, std::string_view joint) const {
  const mjModel* m = model_.get();
  const std::optional<int> key_id = FindId("key", key);
  const std::optional<int> joint_id = FindId("joint", joint);
  if (!key_id || !joint_id) return std::nullopt;
  const int type = m->jnt_type[*joint_id];
  if (type != mjJNT_HINGE && type != mjJNT_SLIDE) return std::nullopt;
  return m->key_qpos[*key_id * m->nq + m->jnt_qposadr[*joint_id]];
}

std::vector<std::string> Model::JointNames() const {
  std::vector<std::string> names;
  for (int j = 0; j < model_->njnt; ++j) names.emplace_back(model_->names + model_->name_jntadr[j]);
  return names;
}

std::optional<QposAddress> Model::JointQposAddress(std::string_view joint) const {
  const std::optional<int> id = FindId("joint", joint);
  if (!id) return std::nullopt;
  const int type = model_->jnt_type[*id];
  if (type != mjJNT_HINGE && type != mjJNT_SLIDE) return std::nullopt;
  return QposAddress{model_->jnt_qposadr[*id]};
}

void Model::ApplyLoadOptions(const LoadOptions& options) {
  const std::string& preset = options.gain_preset;
  const bool declared =
      !preset.empty() && mj_name2id(model_.get(), mjOBJ_NUMERIC, (kGainPresetPrefix + preset).c_str()) >= 0;
  if (!preset.empty() && (declared || !options.gain_preset_if_declared)) ApplyGainPreset(preset);
  if (options.kp) ApplyKp(*options.kp);
}

void Model::ApplyGainPreset(const std::string& name) {
  mjModel* m = model_.get();
  const std::string full_name = kGainPresetPrefix + name;
  const int id = mj_name2id(m, mjOBJ_NUMERIC, full_name.c_str());
  const std::vector<std::string> declared = id >= 0 ? std::vector<std::string>{} : GainPresetNames();
  TB_THROW_UNLESS(id >= 0, "sim::Model: '", source_, "' declares no gain preset '", name, "'; it declares ",
                  declared.empty() ? "none (it runs on its own gains without a preset)" : FormatNameList(declared));
  TB_THROW_UNLESS(m->numeric_size[id] == kGainPresetSize || m->numeric_size[id] == kGainPresetSizeWithKv,
                  "sim::Model: gain preset '", name, "' in '", source_, "' has ", m->numeric_size[id],
                  " values; expected ", kGainPresetSize, " [kp, force limit, damping, armature, frictionloss] or ",
                  kGainPresetSizeWithKv, " (the same and kv)");
  const mjtNum* values = m->numeric_data + m->numeric_adr[id];
  const mjtNum kp = values[0], force_limit = values[1], damping = values[2], armature = values[3],
               frictionloss = values[4];
  const mjtNum kv = m->numeric_size[id] == kGainPresetSizeWithKv ? values[5] : 0.0;
  // Checked here, where the numbers are named: a NaN gain would only surface later as an IK or instability error.
  constexpr std::array<const char*, 6> kNames = {"kp", "force limit", "damping", "armature", "frictionloss", "kv"};
  for (int i = 0; i < m->numeric_size[id]; ++i) {
    TB_THROW_UNLESS(std::isfinite(values[i]) && values[i] >= 0, "sim::Model: gain preset '", name, "' in '", source_,
                    "': ", kNames[static_cast<std::size_t>(i)], " is ", values[i], "; expected a finite value >= 0");
  }
  TB_THROW_UNLESS(kp > 0 && force_limit > 0, "sim::Model: gain preset '", name, "' in '", source_,
                  "': kp and the force limit must be > 0, got ", kp, " and ", force_limit);
  for (int a = 0; a < m->nu; ++a) {
    if (!internal::IsJointPositionActuator(m, a)) continue;
    m->actuator_gainprm[a * mjNGAIN] = kp;
    m->actuator_biasprm[a * mjNBIAS + 1] = -kp;
    m->actuator_biasprm[a * mjNBIAS + 2] = -kv;
    m->actuator_forcelimited[a] = 1;
    m->actuator_forcerange[2 * a] = -force_limit;
    m->actuator_forcerange[2 * a + 1] = force_limit;
    const int joint = m->actuator_trnid[2 * a];
    const int dof = m->jnt_dofadr[joint];
    m->dof_damping[dof] = damping;
    m->dof_armature[dof] = armature;
    m->dof_frictionloss[dof] = frictionloss;
  }
  // Armature enters the constant quantities the solver scales constraints with (dof_invweight0 and friends).
  mjData* scratch = mj_makeData(m);
  TB_DEMAND(scratch != nullptr);
  mj_setConst(m, scratch);
  mj_deleteData(scratch);
  gain_preset_ = name;
}

void Model::ApplyKp(double kp) {
  TB_THROW_UNLESS(std::isfinite(kp) && kp > 0, "sim::Model: '", source_, "': kp must be > 0 and finite, got ", kp);
  mjModel* m = model_.get();
  for (int a = 0; a < m->nu; ++a) {
    if (!internal::IsJointPositionActuator(m, a)) continue;
    m->actuator_gainprm[a * mjNGAIN] = kp;
    m->actuator_biasprm[a * mjNBIAS + 1] = -kp;
  }
}

int Model::nq() const { return model_->nq; }
int Model::nv() const { return model_->nv; }
int Model::nu() const { return model_->nu; }
double Model::timestep() const { return model_->opt.timestep; }

std::optional<int> Model::FindId(std::string_view type, std::string_view name) const {
  const int object = ObjectType(type);
  const std::string key(name);
  const int id = mj_name2id(model_.get(), object, key.c_str());
  if (id < 0) return std::nullopt;
  return id;
}

std::vector<std::string> Model::Names(std::string_view type) const {
  const int object = ObjectType(type);
  const mjModel* m = model_.get();
  const int count = object == mjOBJ_BODY       ? m->nbody
                    : object == mjOBJ_JOINT    ? m->njnt
                    : object == mjOBJ_SITE     ? m->nsite
                    : object == mjOBJ_ACTUATOR ? m->nu
                    : object == mjOBJ_CAMERA   ? m->ncam
                    : object == mjOBJ_GEOM     ? m->ngeom
                                               : m->nkey;
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) {
    const char* name = mj_id2name(m, object, i);
    names.emplace_back(name != nullptr ? name : "");
  }
  return names;
}

Data::Data(const Model& model)
    : data_(mj_makeData(model.raw())),
      model_id_(model.id()),
      nq_(model.nq()),
      nv_(model.nv()),
      nu_(model.nu()) {
  TB_THROW_UNLESS(data_ != nullptr, "sim::Data: MuJoCo could not allocate data for '", model.source(), "'");
  mj_forward(model.raw(), data_.get());
}

Data::Data(Data&&) noexcept = default;
Data& Data::operator=(Data&&) noexcept = default;
Data::~Data() = default;

double Data::time() const { return data_->time; }
std::span<double> Data::qpos() { return {data_->qpos, static_cast<std::size_t>(nq_)}; }
std::span<const double> Data::qpos() const { return {data_->qpos, static_cast<std::size_t>(nq_)}; }
std::span<double> Data::qvel() { return {data_->qvel, static_cast<std::size_t>(nv_)}; }
std::span<const double> Data::qvel() const { return {data_->qvel, static_cast<std::size_t>(nv_)}; }
std::span<double> Data::ctrl() { return {data_->ctrl, static_cast<std::size_t>(nu_)}; }
std::span<const double> Data::ctrl() const { return {data_->ctrl, static_cast<std::size_t>(nu_)}; }

namespace {

// A typed id out of range is our bug, never bad input: the same policy as a Data of another model.
template <typename T>
T& CheckedElement(T* array, int size, int index) {
  TB_DEMAND(index >= 0 && index < size);
  return array[index];
}

}  // namespace

double& Data::qpos(QposAddress address) { return CheckedElement(data_->qpos, nq_, address.value); }
double Data::qpos(QposAddress address) const { return CheckedElement(data_->qpos, nq_, address.value); }
double& Data::qvel(DofAddress address) { return CheckedElement(data_->qvel, nv_, address.value); }
double Data::qvel(DofAddress address) const { return CheckedElement(data_->qvel, nv_, address.value); }
double& Data::ctrl(ActuatorId actuator) { return CheckedElement(data_->ctrl, nu_, actuator.value); }
double Data::ctrl(ActuatorId actuator) const { return CheckedElement(data_->ctrl, nu_, actuator.value); }

void Step(const Model& model, Data& data) {
  TB_DEMAND(data.model_id() == model.id());
  mj_step(model.raw(), data.raw());
}

void Forward(const Model& model, Data& data) {
  TB_DEMAND(data.model_id() == model.id());
  mj_forward(model.raw(), data.raw());
}

void Reset(const Model& model, Data& data, std::string_view keyframe) {
  TB_DEMAND(data.model_id() == model.id());
  const mjModel* m = model.raw();
  if (keyframe.empty()) {
    mj_resetData(m, data.raw());
  } else {
    const std::optional<int> key = model.FindId("key", keyframe);
    TB_THROW_UNLESS(key.has_value(), "sim::Reset(): '", model.source(), "' has no keyframe '", keyframe,
                    "'; it has ", FormatNameList(model.KeyframeNames()));
    mj_resetDataKeyframe(m, data.raw(), *key);
  }
  mj_forward(m, data.raw());
}

int StepWarnings::total() const {
  int sum = 0;
  for (const int count : counts) sum += count;
  return sum;
}

std::string_view StepWarnings::KindName(std::size_t kind) {
  static constexpr std::array<std::string_view, kNumWarningKinds> kNames = {
      "inertia", "contactfull", "cnstrfull", "vgeomfull", "badqpos", "badqvel", "badqacc", "badctrl"};
  return kind < kNames.size() ? kNames[kind] : std::string_view("unknown");
}

std::string StepWarnings::ToString() const {
  std::ostringstream out;
  bool first = true;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    if (counts[k] == 0) continue;
    out << (first ? "" : ", ") << KindName(k) << " x" << counts[k];
    first = false;
  }
  return first ? std::string("none") : out.str();
}

StepWarnings TakeWarnings(Data& data) {
  StepWarnings warnings;
  mjData* d = data.raw();
  for (std::size_t k = 0; k < kNumWarningKinds; ++k) {
    warnings.counts[k] = d->warning[k].number;
    d->warning[k].number = 0;
  }
  return warnings;
}

int MujocoVersion() { return mj_version(); }

}  // namespace tb::sim
