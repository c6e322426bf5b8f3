#include "smoothstack/robot.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/parsers/srdf.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "description_source.hpp"
#include "smoothstack/errors.hpp"

namespace smoothstack {

namespace {

using detail::fileExists;
using detail::looksLikeXml;

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string number(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

// The SRDF's <rotor_params> (<joint name=".." mass="I_r" gear_ratio="n"/>, the format of
// pinocchio::srdf::loadRotorParameters and example-robot-data's SRDFs): rotorInertia and
// rotorGearRatio of each listed joint the model has, and its armature I_r n^2, as
// example-robot-data's loaders set it. Read here rather than by Pinocchio's loader, which
// takes a file only, throws when the element is absent and accepts NaN or negative inertias.
void loadRotorParameters(pinocchio::Model& model, const std::string& srdf, bool xml) {
  namespace pt = boost::property_tree;
  pt::ptree tree;
  try {
    if (xml) {
      std::istringstream in(srdf);
      pt::read_xml(in, tree);
    } else {
      pt::read_xml(srdf, tree);
    }
  } catch (const pt::ptree_error& e) {
    throw InvalidInput(std::string("cannot read the SRDF's rotor parameters: ") + e.what());
  }
  const auto robot = tree.get_child_optional("robot");
  if (!robot) return;
  for (const auto& [tag, element] : *robot) {
    if (tag != "rotor_params") continue;
    for (const auto& [joint_tag, joint] : element) {
      if (joint_tag != "joint") continue;
      const std::string name = joint.get<std::string>("<xmlattr>.name", "");
      const auto inertia = joint.get_optional<double>("<xmlattr>.mass");
      const auto ratio = joint.get_optional<double>("<xmlattr>.gear_ratio");
      if (name.empty() || !inertia || !ratio) {
        throw InvalidInput("SRDF rotor_params: joint '" + name +
                           "' needs a name, a rotor inertia 'mass' [kg.m^2] and a 'gear_ratio', "
                           "numbers");
      }
      if (!std::isfinite(*inertia) || *inertia < 0.0 || !std::isfinite(*ratio)) {
        throw InvalidInput("SRDF rotor_params: joint '" + name +
                           "' needs a finite rotor inertia >= 0 and a finite gear ratio, got " +
                           number(*inertia) + " and " + number(*ratio));
      }
      if (name == "universe" || !model.existJointName(name)) continue;  // not in this model
      const auto& jm = model.joints[model.getJointId(name)];
      if (jm.nv() != 1) {
        throw InvalidInput("SRDF rotor_params: joint '" + name + "' has " +
                           std::to_string(jm.nv()) + " degrees of freedom, not 1");
      }
      const int iv = jm.idx_v();
      model.rotorInertia[iv] = *inertia;
      model.rotorGearRatio[iv] = *ratio;
      model.armature[iv] = *inertia * *ratio * *ratio;
    }
  }
}

pinocchio::Model loadModel(const RobotDescription& d) {
  pinocchio::Model model;
  const bool xml = looksLikeXml(d.urdf);
  if (!xml && !fileExists(d.urdf)) throw InvalidInput("URDF file not found: '" + d.urdf + "'");
  try {
    if (xml) {
      if (d.free_flyer) {
        pinocchio::urdf::buildModelFromXML(d.urdf, pinocchio::JointModelFreeFlyer(), model);
      } else {
        pinocchio::urdf::buildModelFromXML(d.urdf, model);
      }
    } else if (d.free_flyer) {
      pinocchio::urdf::buildModel(d.urdf, pinocchio::JointModelFreeFlyer(), model);
    } else {
      pinocchio::urdf::buildModel(d.urdf, model);
    }
  } catch (const std::exception& e) {
    throw InvalidInput(std::string("cannot load the URDF") + (xml ? "" : " '" + d.urdf + "'") +
                       ": " + e.what());
  }
  if (!d.srdf.empty()) {
    const bool srdf_xml = looksLikeXml(d.srdf);
    if (!srdf_xml && !fileExists(d.srdf)) {
      throw InvalidInput("SRDF file not found: '" + d.srdf + "'");
    }
    try {
      if (srdf_xml) {
        std::istringstream in(d.srdf);
        pinocchio::srdf::loadReferenceConfigurationsFromXML(model, in, false);
      } else {
        pinocchio::srdf::loadReferenceConfigurations(model, d.srdf, false);
      }
    } catch (const std::exception& e) {
      throw InvalidInput(std::string("cannot load the SRDF: ") + e.what());
    }
    if (d.rotor_parameters) loadRotorParameters(model, d.srdf, srdf_xml);
  }
  return model;
}

}  // namespace

std::string closeMatchesMessage(const std::string& kind, const std::string& name,
                                const std::vector<std::string>& candidates) {
  std::vector<std::pair<std::size_t, std::string>> scored;
  const std::size_t bound = std::max<std::size_t>(2, name.size() / 3);
  for (const auto& c : candidates) {
    const std::size_t d = editDistance(name, c);
    if (d <= bound) scored.emplace_back(d, c);
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> matches;
  for (const auto& s : scored) {
    if (matches.size() < 5) matches.push_back(s.second);
  }
  if (matches.empty() && !name.empty()) {
    const std::string needle = lower(name);
    for (const auto& c : candidates) {
      const std::string l = lower(c);
      if ((l.find(needle) != std::string::npos || needle.find(l) != std::string::npos) &&
          matches.size() < 5) {
        matches.push_back(c);
      }
    }
  }
  std::string msg = "unknown " + kind + " '" + name + "'";
  if (matches.empty()) {
    return msg + " (" + std::to_string(candidates.size()) + " " + kind +
           "s available, no close match)";
  }
  msg += " (closest matches: ";
  for (std::size_t i = 0; i < matches.size(); ++i) {
    msg += (i ? ", '" : "'") + matches[i] + "'";
  }
  return msg + ")";
}

Robot::Robot(const RobotDescription& description) : model_(loadModel(description)) {
  name_ = description.name.empty() ? model_.name : description.name;
  if (!description.locked_joints.empty()) {
    initialise(description.reference);  // q0 of the full model: the values of the locked joints
    std::vector<pinocchio::JointIndex> ids;
    for (const auto& j : description.locked_joints) ids.push_back(jointId(j));
    pinocchio::Model reduced;
    pinocchio::buildReducedModel(model_, ids, q0_, reduced);
    model_ = std::move(reduced);  // keeps the armature of the joints it keeps
  }
  initialise(description.reference);
  if (description.armature) {
    const VectorXd& a = *description.armature;
    const Index na = v_indices_.size();
    if (a.size() != na && a.size() != 1) {
      throw InvalidInput("armature must have one entry per actuated velocity coordinate (" +
                         std::to_string(na) + ") or one for all, got " + std::to_string(a.size()));
    }
    if (!a.allFinite() || (a.array() < 0.0).any()) {
      throw InvalidInput("armature must be finite and >= 0 [kg.m^2 or kg]");
    }
    model_.armature.setZero();
    model_.armature(v_indices_) = a.size() == na ? a : VectorXd::Constant(na, a[0]);
  }
}

Robot::Robot(pinocchio::Model model, const std::string& reference, const std::string& name)
    : model_(std::move(model)) {
  name_ = name.empty() ? model_.name : name;
  initialise(reference);
}

void Robot::initialise(const std::string& reference) {
  // Built in place: copying a pinocchio::Data reads members its constructor leaves
  // uninitialised (an Eigen::LLT's status), which UBSan reports.
  if (model_.armature.size() != model_.nv || !model_.armature.allFinite() ||
      (model_.armature.array() < 0.0).any()) {
    throw InvalidInput("the model's armature must have nv = " + std::to_string(model_.nv) +
                       " finite entries >= 0");
  }
  data_ = std::make_unique<pinocchio::Data>(model_);
  free_flyer_ = model_.njoints > 1 && model_.joints[1].shortname() == "JointModelFreeFlyer";
  joint_ids_.clear();
  joint_names_.clear();
  std::vector<int> qi, vi;
  for (pinocchio::JointIndex j = free_flyer_ ? 2 : 1; j < pinocchio::JointIndex(model_.njoints);
       ++j) {
    const auto& jm = model_.joints[j];
    if (jm.nv() == 0) continue;  // e.g. mimic joints: not driven independently
    joint_ids_.push_back(j);
    joint_names_.push_back(model_.names[j]);
    for (int k = 0; k < jm.nq(); ++k) qi.push_back(jm.idx_q() + k);
    for (int k = 0; k < jm.nv(); ++k) vi.push_back(jm.idx_v() + k);
  }
  unit_norm_.clear();
  unit_norm_fallback_ = false;
  for (pinocchio::JointIndex j = 1; j < pinocchio::JointIndex(model_.njoints); ++j) {
    const auto& jm = model_.joints[j];
    if (jm.nq() == jm.nv()) continue;  // a vector space: nothing to normalise
    const std::string kind = jm.shortname();
    const Index i = jm.idx_q();
    if (kind == "JointModelFreeFlyer") {
      unit_norm_.emplace_back(i + 3, 4);  // x y z, then the quaternion
    } else if (kind == "JointModelSpherical") {
      unit_norm_.emplace_back(i, 4);
    } else if (kind == "JointModelPlanar") {
      unit_norm_.emplace_back(i + 2, 2);  // x y, then cos sin
    } else if (kind.rfind("JointModelRUB", 0) == 0 ||
               kind == "JointModelRevoluteUnboundedUnaligned") {
      unit_norm_.emplace_back(i, 2);
    } else {
      unit_norm_fallback_ = true;  // e.g. a composite joint: Pinocchio's own check
    }
  }
  q_indices_ = Eigen::Map<Eigen::VectorXi>(qi.data(), static_cast<Index>(qi.size()));
  v_indices_ = Eigen::Map<Eigen::VectorXi>(vi.data(), static_cast<Index>(vi.size()));
  // Limits per velocity coordinate; "no limit" in a URDF reads as 0 or a huge value.
  const double inf = std::numeric_limits<double>::infinity();
  auto finite = [](double x) { return std::isfinite(x) && std::abs(x) < 1e10; };
  limits_.position_index.setConstant(model_.nv, -1);
  limits_.position_lower.setConstant(model_.nv, -inf);
  limits_.position_upper.setConstant(model_.nv, inf);
  limits_.velocity.setConstant(model_.nv, inf);
  for (pinocchio::JointIndex j : joint_ids_) {
    const auto& jm = model_.joints[j];
    for (int k = 0; k < jm.nv(); ++k) {
      const int iv = jm.idx_v() + k;
      const double v = model_.velocityLimit(iv);
      if (finite(v) && v > 0.0) limits_.velocity(iv) = v;
    }
    if (jm.nq() == 1 && jm.nv() == 1) {
      const int iq = jm.idx_q();
      const int iv = jm.idx_v();
      const double lo = model_.lowerPositionLimit(iq);
      const double hi = model_.upperPositionLimit(iq);
      if (finite(lo) || finite(hi)) limits_.position_index(iv) = iq;
      if (finite(lo)) limits_.position_lower(iv) = lo;
      if (finite(hi)) limits_.position_upper(iv) = hi;
    }
  }
  configurations_.clear();
  for (const auto& [key, value] : model_.referenceConfigurations) configurations_[key] = value;
  const auto it = configurations_.find(reference);
  if (it != configurations_.end()) {
    validateConfiguration(it->second, ("reference configuration '" + reference + "'").c_str());
    q0_ = it->second;
    pinocchio::normalize(model_, q0_);
  } else if (reference.empty() || reference == "half_sitting") {
    q0_ = pinocchio::neutral(model_);
  } else {
    std::vector<std::string> names;
    for (const auto& kv : configurations_) names.push_back(kv.first);
    throw UnknownName(closeMatchesMessage("reference configuration", reference, names));
  }
  q_ = q0_;
  vdt_.resize(model_.nv);
  last_input_.resize(model_.nq);
  prev_input_.resize(model_.nq);
  updated_ = false;
  prev_updated_ = false;
  can_revert_ = false;
  com_valid_ = false;
}

void Robot::setQ0(const Eigen::Ref<const VectorXd>& q0) {
  validateConfiguration(q0, "q0");
  q0_ = q0;
  pinocchio::normalize(model_, q0_);
}

void Robot::setQuaternionTolerance(double tolerance) {
  if (!std::isfinite(tolerance) || tolerance <= 0.0) {
    throw InvalidInput("quaternion_tolerance must be finite and > 0");
  }
  quaternion_tolerance_ = tolerance;
}

void Robot::velocityBounds(const Eigen::Ref<const VectorXd>& q, double dt,
                           const LimitOptions& options, Eigen::Ref<VectorXd> lower,
                           Eigen::Ref<VectorXd> upper) const {
  validateConfiguration(q);
  if (!std::isfinite(dt) || !(dt > 0.0)) {
    throw InvalidInput("dt must be finite and > 0, got " + std::to_string(dt));
  }
  validateLimitOptions(options);
  if (lower.size() != model_.nv || upper.size() != model_.nv) {
    throw InvalidInput("lower and upper must have nv = " + std::to_string(model_.nv) + " entries");
  }
  smoothstack::velocityBounds(limits_, options, q, dt, lower, upper);
}

VectorXd Robot::lowerLimits() const { return model_.lowerPositionLimit(q_indices_); }
VectorXd Robot::upperLimits() const { return model_.upperPositionLimit(q_indices_); }
VectorXd Robot::velocityLimits() const { return model_.velocityLimit(v_indices_); }
VectorXd Robot::effortLimits() const { return model_.effortLimit(v_indices_); }

pinocchio::JointIndex Robot::jointId(const std::string& name) const {
  if (name != "universe" && model_.existJointName(name)) return model_.getJointId(name);
  std::vector<std::string> names(model_.names.begin() + 1, model_.names.end());
  throw UnknownName(closeMatchesMessage("joint", name, names));
}

pinocchio::FrameIndex Robot::frameId(const std::string& name) const {
  if (model_.existFrame(name)) return model_.getFrameId(name);
  std::vector<std::string> names;
  for (const auto& f : model_.frames) names.push_back(f.name);
  throw UnknownName(closeMatchesMessage("frame", name, names));
}

void Robot::checkFrameId(Index id) const {
  if (id < 0 || id >= static_cast<Index>(model_.nframes)) {
    throw InvalidInput("frame id " + std::to_string(id) + " out of range [0, " +
                       std::to_string(model_.nframes) + ")");
  }
}

const std::string& Robot::frameName(pinocchio::FrameIndex id) const {
  return model_.frames[id].name;
}

void Robot::validateConfiguration(const Eigen::Ref<const VectorXd>& q, const char* what) const {
  if (q.size() != model_.nq) {
    throw InvalidInput(std::string(what) + " must have " + std::to_string(model_.nq) +
                       " entries, got " + std::to_string(q.size()));
  }
  if (!q.allFinite()) throw InvalidInput(std::string(what) + " must be finite (got NaN or Inf)");
  bool normalized = true;
  for (const auto& [start, size] : unit_norm_) {
    normalized =
        normalized && std::abs(q.segment(start, size).norm() - 1.0) < quaternion_tolerance_;
  }
  if (unit_norm_fallback_) {
    normalized = normalized && pinocchio::isNormalized(model_, q, quaternion_tolerance_);
  }
  if (!normalized) {
    std::ostringstream tol;
    tol << quaternion_tolerance_;
    throw InvalidInput(std::string(what) +
                       " has a quaternion (or unit complex) that is not normalized within " +
                       tol.str());
  }
}

bool Robot::update(const Eigen::Ref<const VectorXd>& q) {
  validateConfiguration(q);
  if (updated_ && (last_input_.array() == q.array()).all()) return false;
  prev_input_.swap(last_input_);
  prev_updated_ = updated_;
  last_input_ = q;
  compute();
  can_revert_ = true;
  return true;
}

void Robot::revert() {
  if (!can_revert_) return;
  can_revert_ = false;
  last_input_.swap(prev_input_);
  if (prev_updated_) {
    compute();
  } else {
    updated_ = false;
    com_valid_ = false;
    ++revision_;
  }
}

void Robot::compute() {
  q_ = last_input_;
  if (model_.nq != model_.nv) pinocchio::normalize(model_, q_);
  pinocchio::computeJointJacobians(model_, *data_, q_);  // includes the forward kinematics
  pinocchio::updateFramePlacements(model_, *data_);
  updated_ = true;
  com_valid_ = false;
  ++revision_;
}

VectorXd Robot::integrate(const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& v,
                          double dt) const {
  VectorXd out(model_.nq);
  integrateInto(q, v, dt, out);
  return out;
}

void Robot::integrateInto(const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& v,
                          double dt, Eigen::Ref<VectorXd> out) const {
  validateConfiguration(q);
  if (v.size() != model_.nv) {
    throw InvalidInput("v must have " + std::to_string(model_.nv) + " entries, got " +
                       std::to_string(v.size()));
  }
  if (!v.allFinite()) throw InvalidInput("v must be finite (got NaN or Inf)");
  if (!std::isfinite(dt)) throw InvalidInput("dt must be finite");
  if (out.size() != model_.nq) throw InvalidInput("out must have nq entries");
  vdt_ = v * dt;
  if (out.data() == q.data()) {  // in place: Pinocchio reads q while it writes out
    qnext_.resize(model_.nq);    // (allocates at the first in-place call only)
    pinocchio::integrate(model_, q, vdt_, qnext_);
    out = qnext_;
  } else {
    pinocchio::integrate(model_, q, vdt_, out);
  }
  if (model_.nq != model_.nv) pinocchio::normalize(model_, out);
}

VectorXd Robot::difference(const Eigen::Ref<const VectorXd>& q0,
                           const Eigen::Ref<const VectorXd>& q1) const {
  validateConfiguration(q0, "q0");
  validateConfiguration(q1, "q1");
  VectorXd a = q0, b = q1;
  pinocchio::normalize(model_, a);
  pinocchio::normalize(model_, b);
  VectorXd out(model_.nv);
  pinocchio::difference(model_, a, b, out);
  return out;
}

VectorXd Robot::neutral() const { return pinocchio::neutral(model_); }

void Robot::requireUpdated(const char* what) const {
  if (!updated_) {
    throw NotUpdated(std::string(what) + " of robot '" + name_ +
                     "' queried before the first update(q)");
  }
}

const VectorXd& Robot::q() const {
  requireUpdated("q");
  return q_;
}

const pinocchio::SE3& Robot::framePlacement(pinocchio::FrameIndex id) const {
  requireUpdated("frame placement");
  return data_->oMf[id];
}

void Robot::frameJacobian(pinocchio::FrameIndex id, pinocchio::ReferenceFrame rf,
                          Eigen::Ref<MatrixXd> J) const {
  requireUpdated("frame Jacobian");
  J.setZero();  // getFrameJacobian writes the columns of the frame's support only
  pinocchio::getFrameJacobian(model_, *data_, id, rf, J);
}

void Robot::ensureCom() const {
  requireUpdated("the centre of mass");
  if (!com_valid_) {
    // Reuses the joint Jacobians of update(); also fills data.com[0].
    pinocchio::jacobianCenterOfMass(model_, *data_, false);
    com_valid_ = true;
  }
}

const Eigen::Vector3d& Robot::com() const {
  ensureCom();
  return data_->com[0];
}

const pinocchio::Data::Matrix3x& Robot::comJacobian() const {
  ensureCom();
  return data_->Jcom;
}

}  // namespace smoothstack
