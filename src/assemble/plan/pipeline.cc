#include "assemble/plan/pipeline.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <string>

#include "assemble/common/error.h"
#include "assemble/common/log.h"
#include "assemble/common/timer.h"
#include "assemble/contact/grasp.h"
#include "assemble/disassembly/contact_check.h"
#include "assemble/motion/path_check.h"

namespace assemble::plan {

namespace {

// A contact of the contact level in the plan's form.
PlanContact ToPlanContact(const contact::ContactResult& c,
                          const contact::ContactPlanner& contacts) {
  PlanContact pc;
  pc.mu = contacts.gripper().mu;
  pc.points_P = c.points_P;
  pc.normals_P = c.normals_P;
  switch (c.status) {
    case contact::ContactStatus::kGrasp:
      pc.kind = PlanContact::Kind::kGrasp;
      pc.quality = c.quality;
      pc.X_PG = c.X_PG;
      if (c.press) {
        PlanPress press;
        press.segment = c.press->segment;
        press.X_WP_release = c.press->X_WP_release;
        press.length = c.press->length;
        press.point_P = c.press->point_P;
        press.normal_P = c.press->normal_P;
        press.force_P = c.press->force_P;
        pc.press = press;
      }
      break;
    case contact::ContactStatus::kSuction:
      pc.kind = PlanContact::Kind::kSuction;
      pc.mu = contacts.suction().at(c.cup).mu;
      pc.quality = c.quality;
      pc.utilisation = c.utilisation;
      pc.cup = c.cup;
      pc.X_PC = c.X_PC;
      break;
    case contact::ContactStatus::kPush:
      pc.kind = PlanContact::Kind::kPush;
      pc.force_P = c.force_P;
      pc.residual = c.quality;
      break;
    case contact::ContactStatus::kNone:
      pc.kind = PlanContact::Kind::kNone;
      pc.status = c.reason;
      break;
  }
  return pc;
}

// The part turned to rest on another hull face at the same spot: rotation R_WP, the centre of
// its bounding box over that of the box at X_rest (along the table), its lowest point on the
// table.
Eigen::Isometry3d PlaceAtSpot(const geometry::Part& part, const Eigen::Matrix3d& R_WP,
                              const Eigen::Isometry3d& X_rest, const motion::Table& table) {
  const auto box_centre = [&](const Eigen::Isometry3d& X) -> Eigen::Vector3d {
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& v : part.mesh.vertices) box.extend(X * v);
    return box.center();  // evaluated here: the box is gone after the return
  };
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_WP;
  X.translation() = box_centre(X_rest) - box_centre(X);
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& v : part.mesh.vertices)
    lowest = std::min(lowest, table.HeightOf(X * v));
  X.translation() -= lowest * table.up_W;
  return X;
}

// The tool a contact uses: 0 the gripper (grasps and pushes), 1 + k suction cup k, -1 none.
int ToolOf(const contact::ContactResult& contact) {
  switch (contact.status) {
    case contact::ContactStatus::kGrasp:
    case contact::ContactStatus::kPush:
      return 0;
    case contact::ContactStatus::kSuction:
      return 1 + static_cast<int>(contact.cup);
    case contact::ContactStatus::kNone:
      break;
  }
  return -1;
}

// Each step's contact among its choices (the best grasp, the best suction hold; a push or none
// when neither holds), least total cost over the sequence: (1 − HoldScore) per step plus
// tool_change_cost per change of tool between consecutive steps that both use one. A shortest
// path over (step, tool) by dynamic programming; ties keep the contact level's own choice (the
// grasp before the suction hold), so a one-tool cell's plan is exactly its best contacts.
void ChooseTools(const geometry::Assembly& assembly, const contact::ContactPlanner& contacts,
                 Plan* plan, std::vector<StepReport>* reports) {
  const std::size_t n = reports->size();
  const double change = contacts.options().tool_change_cost;
  // Per step, the options: (tool, contact, cost).
  struct Option {
    int tool = -1;
    const contact::ContactResult* contact = nullptr;
    double cost = 0;
  };
  std::vector<std::vector<Option>> options(n);
  for (std::size_t k = 0; k < n; ++k) {
    const contact::ContactReport& choices = (*reports)[k].choices;
    const std::size_t part = plan->steps[k].part;
    double best_epsilon = 0;
    if (!choices.grasps.empty()) {
      const contact::GraspPair* best = contacts.Model(assembly.geometry(part)).RankedPair(0);
      best_epsilon = best != nullptr ? best->epsilon : 0;
    }
    for (const contact::ContactResult* c :
         {choices.grasps.empty() ? nullptr : &choices.grasps[0], &choices.suction}) {
      if (c == nullptr || c->status == contact::ContactStatus::kNone) continue;
      options[k].push_back({ToolOf(*c), c, 1 - contact::HoldScore(*c, best_epsilon)});
    }
    if (options[k].empty()) options[k].push_back({ToolOf(choices.best), &choices.best, 1});
  }
  // cost[k][i]: the least cost of steps 0..k with step k on option i; from[k][i] its predecessor.
  std::vector<std::vector<double>> cost(n);
  std::vector<std::vector<std::size_t>> from(n);
  for (std::size_t k = 0; k < n; ++k) {
    cost[k].assign(options[k].size(), 0);
    from[k].assign(options[k].size(), 0);
    for (std::size_t i = 0; i < options[k].size(); ++i) {
      double least = k == 0 ? 0 : std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; k > 0 && j < options[k - 1].size(); ++j) {
        const int a = options[k - 1][j].tool, b = options[k][i].tool;
        const double c = cost[k - 1][j] + (a >= 0 && b >= 0 && a != b ? change : 0);
        if (c < least - 1e-12) {
          least = c;
          from[k][i] = j;
        }
      }
      cost[k][i] = least + options[k][i].cost;
    }
  }
  if (n == 0) return;
  std::size_t pick = 0;
  for (std::size_t i = 1; i < options[n - 1].size(); ++i) {
    if (cost[n - 1][i] < cost[n - 1][pick] - 1e-12) pick = i;
  }
  for (std::size_t k = n; k-- > 0;) {
    const contact::ContactResult& chosen = *options[k][pick].contact;
    if (plan->steps[k].motion_status == "ok") {
      StepReport& report = (*reports)[k];
      report.contact_status = chosen.status;
      report.contact_reason = chosen.reason;
      plan->steps[k].contact = ToPlanContact(chosen, contacts);
    }
    pick = from[k][pick];
  }
}

// A press's release pose put into the step's path (PlanPress::from); the path's shape does not
// change, as the pose lies on the segment it names.
void InsertReleasePose(PlanStep* step) {
  if (!step->contact.press) return;
  PlanPress& press = *step->contact.press;
  std::vector<Eigen::Isometry3d>& path = step->path;
  ASSEMBLE_THROW_UNLESS(press.segment + 1 < path.size(), "press on segment {} of a {}-pose path",
                        press.segment, path.size());
  const auto at = [&](std::size_t i) {
    return (path[i].translation() - press.X_WP_release.translation()).norm() <=
           1e-9 * (1 + path[i].translation().norm());
  };
  if (at(press.segment)) {
    press.from = press.segment;
  } else if (at(press.segment + 1)) {
    press.from = press.segment + 1;
  } else {
    press.from = press.segment + 1;
    path.insert(path.begin() + static_cast<long>(press.from), press.X_WP_release);
    if (step->insertion_start >= press.from) ++step->insertion_start;
  }
}

// What the stages after the motion level share.
struct StageContext {
  const geometry::Assembly& assembly;
  const SequenceResult& sequence;
  const contact::ContactPlanner& contacts;
  const motion::Table& table;
  const motion::MotionOptions& motion_options;
};

// RunPipeline's contact stage for one step: its motion `m` and the best contact along it.
using SolveStep =
    std::function<void(std::size_t k, const motion::Motion& m, PlanStep& step, StepReport& report)>;

// A report's grasps, then its suction hold, as tools RRT-Connect keeps clear with the part.
std::vector<motion::AttachedTool> HoldsAsTools(const contact::ContactPlanner& contacts,
                                               const contact::ContactReport& holds) {
  std::vector<motion::AttachedTool> tools;
  const contact::Gripper& g = contacts.gripper();
  for (const contact::ContactResult& grasp : holds.grasps) {
    const contact::GraspPair pair = contact::GraspPairOf(grasp);
    motion::AttachedTool tool;
    tool.mesh_P = contact::GripperMesh(pair, grasp.X_PG, g);
    tool.thinnest = std::numeric_limits<double>::infinity();
    for (const contact::ToolBox& box : contact::GripperBoxes(pair, grasp.X_PG, g)) {
      tool.thinnest = std::min(tool.thinnest, box.size.minCoeff());
    }
    tools.push_back(std::move(tool));
  }
  if (holds.suction.status == contact::ContactStatus::kSuction) {
    const contact::SuctionCup& cup = contacts.suction().at(holds.suction.cup);
    motion::AttachedTool tool;
    tool.mesh_P = contact::SuctionMesh(holds.suction.X_PC, cup);
    tool.thinnest =
        2 * std::min({cup.stem_radius, 0.5 * cup.cup_height, 0.5 * cup.flange_thickness});
    tools.push_back(std::move(tool));
  }
  return tools;
}

// A regrasp's turn for step k: from the resting pose X_rest up by the part's size (`radius`)
// plus the tool's reach, turned to X_place's orientation, down onto X_place; checked against the
// resting parts and the table (motion::CheckMotion), then given a hold by the contact level.
// Returns the turn and its hold, or nullopt (with a debug line saying why).
std::optional<std::pair<std::vector<Eigen::Isometry3d>, contact::ContactResult>> RegraspTurn(
    const StageContext& c, std::size_t k, const Eigen::Isometry3d& X_rest,
    const Eigen::Isometry3d& X_place, double radius, const motion::Motion& rest_motion,
    const std::vector<Eigen::Isometry3d>& X_WP_rest) {
  const std::size_t part = c.sequence.order[k];
  const double lift = 2 * radius + c.motion_options.tool_reach;
  std::vector<Eigen::Isometry3d> turn = {X_rest, X_rest, X_place, X_place};
  turn[1].translation() += lift * c.table.up_W;
  turn[2].translation() += lift * c.table.up_W;
  motion::Motion turn_motion;
  turn_motion.part = part;
  turn_motion.status = motion::MotionStatus::kSolved;
  turn_motion.resting_parts = rest_motion.resting_parts;
  turn_motion.static_parts = rest_motion.static_parts;
  turn_motion.path_W = turn;
  turn_motion.insertion_begin = turn.size() - 1;
  turn_motion.validity_step = rest_motion.validity_step > 0 ? rest_motion.validity_step
                                                            : 0.01 * c.assembly.Diagonal();
  const motion::PathCheck clear =
      motion::CheckMotion(c.assembly, turn_motion, X_WP_rest, c.motion_options);
  if (!clear.valid) {
    log::Debug("step {}: regrasp placement at ({}): the turn is not free: {}", k + 1,
               fmt::join(X_place.translation(), ", "), clear.message);
    return std::nullopt;
  }
  contact::ContactQuery query;
  query.part = &c.assembly.geometry(part);
  query.motion_W = turn;
  query.holds_only = true;
  for (std::size_t q : rest_motion.resting_parts) {
    query.obstacles.push_back({&c.assembly.geometry(q).collision_mesh(), X_WP_rest[q]});
  }
  query.table_height = c.table.height;
  query.up = c.table.up_W;
  contact::ContactResult hold = c.contacts.Plan(query);
  if (hold.status == contact::ContactStatus::kNone) {
    log::Debug("step {}: regrasp placement at ({}): no hold for the turn: {}", k + 1,
               fmt::join(X_place.translation(), ", "), hold.reason);
    return std::nullopt;
  }
  return std::make_pair(std::move(turn), std::move(hold));
}

// The regrasp stage of RunPipeline for `steps` (those still without a contact): each part is
// turned at its resting spot onto another stable hull face (most stable first, at most
// kRegraspPlacements) with a hold for the turn (RegraspTurn), released, and its motion planned
// again from there; the first placement whose motion gets a contact is kept, the step then
// carrying PlanStep::regrasp.
void RegraspWhereNeeded(const StageContext& c, const motion::MotionPlan& motions,
                        const std::vector<std::size_t>& steps, const SolveStep& solve_step,
                        Plan* plan, std::vector<StepReport>* reports) {
  constexpr std::size_t kRegraspPlacements = 4;
  for (std::size_t k : steps) {
    const std::size_t part = c.sequence.order[k];
    const geometry::PartGeometry& geometry = c.assembly.geometry(part);
    const Eigen::Isometry3d X_rest = plan->X_WP_rest[part];
    const Eigen::Vector3d down_P = X_rest.linear().transpose() * -c.table.up_W;
    double radius = 0;
    const Eigen::Vector3d centre = c.assembly.part(part).mesh.Bounds().center();
    for (const Eigen::Vector3d& v : geometry.hull_vertices()) {
      radius = std::max(radius, (v - centre).norm());
    }
    std::size_t tried = 0;
    for (const motion::StablePlacement& placement : motion::StablePlacementsOfHull(
             geometry.convex_hull(), geometry.mass_properties().center_of_mass, c.table.up_W)) {
      if (tried == kRegraspPlacements) break;
      if (placement.stability() <= 0 || placement.normal_P.dot(down_P) > 1 - 1e-6) continue;
      ++tried;
      const Eigen::Isometry3d X_place =
          PlaceAtSpot(c.assembly.part(part), placement.R_WP, X_rest, c.table);
      const auto turn = RegraspTurn(c, k, X_rest, X_place, radius, motions.motions[k],
                                    plan->X_WP_rest);
      if (!turn) continue;
      std::vector<Eigen::Isometry3d> rest_after = plan->X_WP_rest;
      rest_after[part] = X_place;
      motion::MotionOptions from_there = c.motion_options;
      from_there.only_steps = {k};
      const motion::MotionPlan again = motion::PlanMotions(
          c.assembly, c.sequence.order, c.sequence.removal_paths, rest_after, from_there);
      if (again.motions[k].status != motion::MotionStatus::kSolved) continue;
      PlanStep step;
      StepReport report;
      solve_step(k, again.motions[k], step, report);
      if (report.contact_status == contact::ContactStatus::kNone) {
        log::Debug("step {}: regrasp placement {}: no contact from there: {}", k + 1, tried,
                   report.contact_reason);
        continue;
      }
      step.regrasp = PlanRegrasp{X_place, turn->first, ToPlanContact(turn->second, c.contacts)};
      report.rrt_ms += (*reports)[k].rrt_ms;
      plan->steps[k] = std::move(step);
      (*reports)[k] = std::move(report);
      break;
    }
  }
}

}  // namespace

std::unique_ptr<disassembly::ContactExecutabilityCheck> Sequencer::MakeContactCheck(
    const geometry::Assembly& assembly, const contact::ContactOptions& options) const {
  const bool same =
      shared_contacts_ != nullptr &&
      shared_contacts_->options() == contact::ForAssembly(options, assembly) &&
      shared_contacts_->gripper() == contact::ResolveGripper(options.gripper, assembly.Diagonal());
  if (same) {
    return std::make_unique<disassembly::ContactExecutabilityCheck>(assembly, shared_contacts_);
  }
  return std::make_unique<disassembly::ContactExecutabilityCheck>(assembly, options);
}

SequenceResult PhysicsSequencer::Sequence(const geometry::Assembly& assembly) {
  SequenceResult out;
  if (assembly.num_parts() > disassembly::kMaxParts) {
    out.message = fmt::format("{} parts; disassembly supports at most {}", assembly.num_parts(),
                              disassembly::kMaxParts);
    return out;
  }
  const disassembly::PhysicsRemovalOracle oracle(assembly, removal_);
  const disassembly::AlwaysExecutable always;
  std::unique_ptr<disassembly::ContactExecutabilityCheck> check;
  if (contact_check_) check = MakeContactCheck(assembly, contact_);
  const disassembly::ExecutabilityCheck& exec =
      check ? static_cast<const disassembly::ExecutabilityCheck&>(*check) : always;
  result_ = disassembly::PlanDisassembly(assembly, oracle, exec, planner_);
  const disassembly::PlannerStats& st = result_.stats;
  out.summary = fmt::format(
      "{} states, {} removal questions ({} answered by the cache), {} sweeps, {} simulations ({} "
      "more skipped as remembered failures), {} removals refused by the contact check",
      st.states, st.removal_queries, st.cache_hits_success + st.cache_hits_failure,
      st.translation_sweeps, st.simulations, st.simulations_skipped, st.exec_rejections);
  if (result_.status != disassembly::PlanStatus::kSolved) {
    out.message = fmt::format("{}{}{}", disassembly::ToString(result_.status),
                              result_.message.empty() ? "" : ": ", result_.message);
    return out;
  }
  out.solved = true;
  out.order = result_.sequence;  // assembly order: the removal order reversed
  out.removal_paths = disassembly::RemovalPathsInAssemblyOrder(result_);
  return out;
}

PipelineResult RunPipeline(const geometry::Assembly& assembly, Sequencer& sequencer,
                           const PipelineOptions& options) {
  PipelineResult result;
  Plan& plan = result.plan;
  plan.assembly = &assembly;
  plan.seed = options.seed;
  const Stopwatch total;

  // The contact level's planner, offered to the sequencer's contact check (same options: the
  // per-part grasp models are then built once, not once per level).
  contact::ContactOptions contact_options = contact::ForAssembly(options.contact, assembly);
  contact_options.seed = options.seed;
  const auto shared_contacts =
      std::make_shared<const contact::ContactPlanner>(contact_options, assembly.Diagonal());
  const contact::ContactPlanner& contacts = *shared_contacts;
  struct Withdraw {  // the offer ends with level 1, also when it throws
    Sequencer& sequencer;
    ~Withdraw() { sequencer.ShareContactPlanner(nullptr); }
  };

  // Level 1: the sequence.
  Stopwatch clock;
  sequencer.ShareContactPlanner(shared_contacts);
  const SequenceResult sequence = [&] {
    const Withdraw withdraw{sequencer};
    return sequencer.Sequence(assembly);
  }();
  plan.times.sequence_ms = clock.ElapsedMs();
  result.sequence_summary = sequence.summary;
  if (!sequence.solved) {
    result.status = PipelineResult::Status::kNoSequence;
    result.message = "no assembly sequence: " + sequence.message;
    plan.times.total_ms = total.ElapsedMs();
    return result;
  }
  plan.sequence = sequence.order;

  // Level 2: resting poses, then motions. A part rests on its most stable placement that leaves
  // a grasp the gripper can keep from the table to the assembled pose: checked by the contact
  // level on the pick (the resting pose and a lift) followed by the insertion (the reversed
  // removal path, with the parts already assembled as obstacles), the poses where a grasp that
  // suits the resting orientation most often fails (a panel picked flat by its edges cannot be
  // set upright on the table by the same edges). The free-space motion between them is not
  // known yet; the contact level checks the whole motion afterwards.
  clock.Restart();
  const motion::Table table = motion::TableOf(assembly);
  motion::RestingOptions resting_options = options.resting;
  resting_options.seed = options.seed;
  std::vector<std::size_t> position(assembly.num_parts(), 0);
  for (std::size_t k = 0; k < sequence.order.size(); ++k) position[sequence.order[k]] = k;
  // The pick (the resting pose and a lift) followed by the insertion (the reversed removal path,
  // at most 16 of its poses), with the free-space motion between them not known yet (a jump).
  const auto pick_and_insert = [&](std::size_t part, const Eigen::Isometry3d& X_rest) {
    Eigen::Isometry3d lifted = X_rest;
    lifted.translation() += 0.05 * assembly.Diagonal() * table.up_W;
    contact::ContactQuery query;
    query.part = &assembly.geometry(part);
    query.motion_W = {X_rest, lifted};
    query.jumps = {2};  // from the lift to the insertion: the free-space motion, not planned yet
    query.holds_only = true;
    query.press_end = contact::PressEnd::kLast;
    const std::size_t k = position[part];
    const std::vector<Eigen::Isometry3d>& removal = sequence.removal_paths[k];
    if (removal.empty()) {
      query.motion_W.push_back(assembly.part(part).X_WP);
    } else {
      // At most 16 poses of it, evenly spaced, ends included: this only chooses a grasp to plan
      // with (the contact level checks the whole motion afterwards), and a long removal path has
      // hundreds of poses to check for each of thousands of grasps.
      const std::size_t m = removal.size();
      const std::size_t count = std::min<std::size_t>(m, 16);
      for (std::size_t j = 0; j < count; ++j) {
        const std::size_t index = count == 1 ? 0 : (m - 1) * (count - 1 - j) / (count - 1);
        query.motion_W.push_back(removal[index]);
      }
    }
    for (std::size_t j = 0; j < k; ++j) {
      const std::size_t q = sequence.order[j];
      query.obstacles.push_back(
          {&assembly.geometry(q).collision_mesh(), assembly.part(q).X_WP, &assembly.geometry(q)});
    }
    query.table_height = table.height;
    query.up = table.up_W;
    return query;
  };
  // The graspability test places the part on the table beside the assembled blueprint: the
  // layout puts every resting part beyond the site's clearance ring, so the parts assembled
  // before it are no obstacle to the pick. (Lowered where it is assembled, the pick would be
  // checked in the middle of them, against fingers that may even lie wholly inside a part,
  // which the contact level's surface test cannot see; two of the IKEA table's boards and the
  // bookcase's plinth were rested on placements "without a grasp" that way.)
  const Eigen::AlignedBox3d site = assembly.Bounds();
  const Eigen::Vector3d aside = table.up_W.unitOrthogonal();
  resting_options.graspable = [&, site, aside](std::size_t part, const Eigen::Matrix3d& R_WP) {
    Eigen::AlignedBox3d rotated;
    double lowest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& v : assembly.part(part).mesh.vertices) {
      rotated.extend(R_WP * v);
      lowest = std::min(lowest, table.up_W.dot(R_WP * v));
    }
    // The centre of the part's box one site diagonal plus its own from the site's centre,
    // aside; its lowest point on the table.
    Eigen::Vector3d t = site.center() - rotated.center() +
                        (site.diagonal().norm() + rotated.diagonal().norm()) * aside;
    t += (table.height - lowest - table.up_W.dot(t)) * table.up_W;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = R_WP;
    X.translation() = t;
    const contact::ContactResult r = contacts.Plan(pick_and_insert(part, X));
    const bool held =
        r.status == contact::ContactStatus::kGrasp || r.status == contact::ContactStatus::kSuction;
    if (!held) {
      log::Debug("resting: part {}, up {} in its frame: no hold for the pick and the insertion: {}",
                 assembly.part(part).id, fmt::join((R_WP.transpose() * table.up_W).eval(), " "),
                 r.reason);
    }
    return held;
  };
  const motion::RestingLayout layout = motion::ComputeRestingPoses(assembly, resting_options);
  result.resting_warnings = layout.warnings;
  plan.table_height = layout.table.height;
  for (const motion::RestingPose& r : layout.poses) {
    plan.X_WP_rest.push_back(r.X_WP);
    plan.resting_status.emplace_back(motion::ToString(r.status));
    plan.resting_note.push_back(r.message);
  }
  motion::MotionOptions motion_options = options.motion;
  motion_options.seed = options.seed;
  // How far below the part the gripper can reach: the diagonal of its box at full opening
  // (contact::GripperBoxes: fingers and palm finger_length + palm_thickness tall, the palm
  // max_opening + 2 finger thicknesses wide, pad_width deep), which holds the contacts.
  const contact::Gripper& g = contacts.gripper();
  // The suction cup reaches its stem and flange behind the contact.
  if (motion_options.tool_reach == 0) {
    if (contact_options.use_gripper) {
      motion_options.tool_reach = std::hypot(g.finger_length + g.palm_thickness,
                                             g.max_opening + 2 * g.finger_thickness, g.pad_width);
    }
    for (const contact::SuctionCup& cup : contacts.suction()) {
      motion_options.tool_reach =
          std::max(motion_options.tool_reach, std::hypot(cup.reach(), cup.flange_radius));
    }
  }
  const motion::MotionPlan motions = motion::PlanMotions(assembly, sequence.order,
                                                         sequence.removal_paths, plan.X_WP_rest,
                                                         motion_options);
  plan.times.motion_ms = clock.ElapsedMs();

  // Level 3: a contact along each whole motion, in parallel (each step is independent).
  clock.Restart();
  plan.gripper = contacts.gripper();
  const std::size_t n = sequence.order.size();
  plan.steps.resize(n);
  result.steps.resize(n);
  const SolveStep solve_step = [&](std::size_t k, const motion::Motion& m, PlanStep& step,
                                   StepReport& report) {
    step.part = sequence.order[k];
    step.statics.assign(sequence.order.begin(), sequence.order.begin() + static_cast<long>(k));
    report.motion_status = m.status;
    report.motion_message = m.message;
    report.rrt_ms = m.rrt_ms;
    step.motion_status = m.status == motion::MotionStatus::kSolved
                             ? "ok"
                             : fmt::format("{}: {}", motion::ToString(m.status), m.message);
    if (m.status != motion::MotionStatus::kSolved) {
      step.path = {plan.X_WP_rest[step.part], assembly.part(step.part).X_WP};
      step.contact.status = "no motion";
      report.contact_reason = "no motion to hold the part along";
      return;
    }
    step.path = m.path_W;
    step.insertion_start = m.insertion_begin;
    step.path_length = PathLength(assembly.part(step.part), step.path);
    contact::ContactQuery query;
    query.part = &assembly.geometry(step.part);
    query.motion_W = step.path;
    query.press_end = contact::PressEnd::kLast;
    for (std::size_t q : m.static_parts) {
      query.obstacles.push_back(
          {&assembly.geometry(q).collision_mesh(), assembly.part(q).X_WP, &assembly.geometry(q)});
    }
    for (std::size_t q : m.resting_parts) {
      query.obstacles.push_back({&assembly.geometry(q).collision_mesh(), plan.X_WP_rest[q]});
    }
    query.table_height = layout.table.height;
    query.up = assembly.up();
    report.choices = contacts.PlanEachTool(query);
    const contact::ContactResult& c = report.choices.best;
    report.contact_status = c.status;
    report.contact_reason = c.reason;
    step.contact = ToPlanContact(c, contacts);
  };
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t k) {
    solve_step(k, motions.motions[k], plan.steps[k], result.steps[k]);
  });
  plan.times.contact_ms = clock.ElapsedMs();

  // Of `steps`, those without a contact so far.
  const auto without_contact = [&](const std::vector<std::size_t>& steps) {
    std::vector<std::size_t> left;
    for (std::size_t k : steps) {
      if (result.steps[k].contact_status == contact::ContactStatus::kNone) left.push_back(k);
    }
    return left;
  };
  // `steps` planned again with `retry` (only_steps set here): each keeps its new motion when
  // the contact level finds a contact along it. `label` names the attempt in debug messages.
  const auto plan_again = [&](motion::MotionOptions retry, std::vector<std::size_t> steps,
                              const std::string& label) {
    retry.only_steps = std::move(steps);
    if (retry.only_steps.empty()) return;
    clock.Restart();
    const motion::MotionPlan again = motion::PlanMotions(assembly, sequence.order,
                                                         sequence.removal_paths, plan.X_WP_rest,
                                                         retry);
    plan.times.motion_ms += clock.ElapsedMs();
    clock.Restart();
    tbb::parallel_for(std::size_t{0}, retry.only_steps.size(), [&](std::size_t r) {
      const std::size_t k = retry.only_steps[r];
      if (again.motions[k].status != motion::MotionStatus::kSolved) {
        log::Debug("step {} ({}): no motion: {}", k + 1, label, again.motions[k].message);
        return;
      }
      PlanStep step;
      StepReport report;
      solve_step(k, again.motions[k], step, report);
      if (report.contact_status == contact::ContactStatus::kNone) {
        log::Debug("step {} ({}): no contact: {}", k + 1, label, report.contact_reason);
        return;
      }
      report.rrt_ms += result.steps[k].rrt_ms;
      plan.steps[k] = std::move(step);
      result.steps[k] = std::move(report);
    });
    plan.times.contact_ms += clock.ElapsedMs();
  };
  std::vector<std::size_t> all_steps(n);
  std::iota(all_steps.begin(), all_steps.end(), std::size_t{0});

  // Steps left without a contact: their motion again with the other ending (the motion is
  // planned for the part alone, so whether a grasp survives coming straight down onto the
  // insertion start or coming in low from the side is only known here).
  if (motion_options.tool_reach > 0) {
    motion::MotionOptions other = motion_options;
    other.descend_onto_insertion = !motion_options.descend_onto_insertion;
    plan_again(other, without_contact(all_steps), "the other ending");
  }

  // Steps still without a contact: the free-space motion planned once more with a tool held in
  // it. Both motions above are planned for the part alone, with only a height rule for whatever
  // holds it, so a hold that clears the pick and the insertion can still hit the table or a part
  // in between. Here each of the step's best grasps that clear its pick and insertion (at most
  // kToolCandidates, best ε first), then its best suction hold, is attached to the part
  // (contact::GripperMesh, contact::SuctionMesh) and RRT-Connect keeps it clear too; the contact
  // level then checks the new motion as any other, and the first that gives a contact is kept.
  constexpr std::size_t kToolCandidates = 3;
  const std::vector<std::size_t> toolless = without_contact(all_steps);
  std::vector<std::vector<motion::AttachedTool>> tools(n);
  clock.Restart();
  tbb::parallel_for(std::size_t{0}, toolless.size(), [&](std::size_t r) {
    const std::size_t k = toolless[r];
    const std::size_t part = sequence.order[k];
    contact::ContactQuery query = pick_and_insert(part, plan.X_WP_rest[part]);
    for (std::size_t q : motions.motions[k].resting_parts) {
      query.obstacles.push_back({&assembly.geometry(q).collision_mesh(), plan.X_WP_rest[q]});
    }
    tools[k] = HoldsAsTools(contacts, contacts.Report(query, kToolCandidates));
    log::Debug("step {}: {} holds clear the pick and the insertion", k + 1, tools[k].size());
  });
  plan.times.contact_ms += clock.ElapsedMs();
  for (std::size_t c = 0; c < kToolCandidates + 1; ++c) {
    motion::MotionOptions held = motion_options;
    held.tools.resize(n);
    std::vector<std::size_t> steps;
    for (std::size_t k : without_contact(toolless)) {
      if (c >= tools[k].size()) continue;
      steps.push_back(k);
      held.tools[k] = tools[k][c];
    }
    plan_again(held, steps, fmt::format("hold {} attached", c + 1));
  }
  // Steps still without a contact: a regrasp (RegraspWhereNeeded).
  clock.Restart();
  RegraspWhereNeeded({assembly, sequence, contacts, table, motion_options}, motions,
                     without_contact(all_steps), solve_step, &plan, &result.steps);
  plan.times.contact_ms += clock.ElapsedMs();

  ChooseTools(assembly, contacts, &plan, &result.steps);
  for (PlanStep& step : plan.steps) InsertReleasePose(&step);
  plan.suction = contacts.suction();
  plan.has_gripper = contact_options.use_gripper;
  plan.density = contact_options.density;
  plan.acceleration = contact_options.acceleration;
  plan.metres_per_unit = contacts.metres_per_unit();
  plan.times.total_ms = total.ElapsedMs();

  std::vector<std::string> problems;
  for (std::size_t k = 0; k < n; ++k) {
    const std::string& id = assembly.part(plan.steps[k].part).id;
    if (result.steps[k].motion_status != motion::MotionStatus::kSolved) {
      problems.push_back(fmt::format("step {} ({}): no motion ({})", k + 1, id,
                                     result.steps[k].motion_message));
    } else if (result.steps[k].contact_status == contact::ContactStatus::kNone) {
      problems.push_back(fmt::format("step {} ({}): no contact ({})", k + 1, id,
                                     result.steps[k].contact_reason));
    }
  }
  if (problems.empty()) {
    result.status = PipelineResult::Status::kComplete;
  } else {
    result.status = PipelineResult::Status::kIncomplete;
    result.message = fmt::format("{} of {} steps incomplete: {}", problems.size(), n, problems[0]);
    for (std::size_t i = 1; i < problems.size(); ++i) result.message += "; " + problems[i];
  }
  return result;
}

}  // namespace assemble::plan
