#pragma once
// The motion port of the mission allocation tests and of the SAE mission fuzzer: it never
// allocates (the last plan is copied into reserved storage with assign_from) and reports plans as
// the motion planner does: a plan sent while another runs ends that one (preempted), and an ended
// plan stays readable as `previous`.
#include <cstdint>

#include "algos/motion/plan.hpp"
#include "fsm/missions/mission.hpp"

namespace sae::test {

struct QuietPort : fsm::MotionPort {
  algos::MotionStatus status;
  algos::Plan last;
  std::uint64_t plans = 0;

  void send(const algos::Plan& plan) override {
    if (status.plan_id != 0) {
      status.previous.plan_id = status.plan_id;
      status.previous.outcome = status.outcome == algos::MotionOutcome::active
                                    ? algos::MotionOutcome::preempted
                                    : status.outcome;
    }
    last.assign_from(plan);
    ++plans;
    status.plan_id = plan.plan_id;
    status.kind = plan.kind;
    status.outcome = algos::MotionOutcome::active;
  }
  void cancel() override {
    if (status.outcome == algos::MotionOutcome::active) end(algos::MotionOutcome::cancelled);
  }
  void set_uncertainty_reference(std::uint32_t) override {}
  void end(algos::MotionOutcome o) {
    status.outcome = o;
    status.previous.plan_id = status.plan_id;
    status.previous.outcome = o;
  }
};

}  // namespace sae::test
