// fsm/README's claim: no heap after start(), 0 allocations over 1000 dispatches with posts,
// queue overflows, transitions across the hierarchy and a trace hook.
#include <catch2/catch.hpp>

#include "engine/allocation_counter.hpp"
#include "fsm/hsm/hsm.hpp"

using namespace sae;
using namespace sae::fsm;

namespace {
enum : StateId { kOn, kIdle, kBusy, kBusyA, kBusyB, kStateCount };
enum : Signal { kToggle = kFirstUserSignal, kStep, kBurst, kNoise };

struct Machine {
  Hsm* hsm = nullptr;
  std::uint64_t trace_records = 0;
  Reply on(const Event& e) { return e.signal == kToggle ? Reply::transition_to(kIdle) : Reply{}; }
  Reply idle(const Event& e) {
    return e.signal == kStep ? Reply::transition_to(kBusy, "step") : Reply::unhandled();
  }
  Reply busy(const Event& e) {
    if (e.signal != kBurst) return Reply::unhandled();
    // More posts than the queue holds: the rest are refused (queue_full, counted).
    for (int i = 0; i < 5; ++i) hsm->post(Event::with(kStep, i));
    return Reply::handled();
  }
  Reply busy_a(const Event& e) {
    return e.signal == kStep ? Reply::transition_to(kBusyB, "a to b") : Reply::unhandled();
  }
  Reply busy_b(const Event& e) {
    return e.signal == kStep ? Reply::transition_to(kBusyA, "b to a") : Reply::unhandled();
  }
};

constexpr StateSpec kStates[kStateCount] = {
    {"on", kTop, kIdle, &member_handler<&Machine::on>},
    {"idle", kOn, kNoInitial, &member_handler<&Machine::idle>},
    {"busy", kOn, kBusyA, &member_handler<&Machine::busy>},
    {"busy_a", kBusy, kNoInitial, &member_handler<&Machine::busy_a>},
    {"busy_b", kBusy, kNoInitial, &member_handler<&Machine::busy_b>},
};

void count_record(void* context, const TraceRecord&) {
  ++static_cast<Machine*>(context)->trace_records;
}
}  // namespace

TEST_CASE("the HSM allocates nothing over 1000 dispatches with posts and overflows") {
  REQUIRE(engine::allocation_counting_enabled());
  Machine machine;
  HsmOptions options;
  options.event_queue_capacity = 3;
  options.max_events_per_dispatch = 2;  // some posts stay queued for the next dispatch
  Hsm hsm(kStates, kStateCount, kOn, &machine, options);
  machine.hsm = &hsm;
  hsm.set_trace_hook(&count_record, &machine);
  REQUIRE(hsm.start());
  const Signal script[] = {kStep, kBurst, kStep, kNoise, kBurst, kToggle, kStep, kBurst};
  std::uint64_t allocations = 0;
  {
    engine::AllocationScope scope;
    for (int i = 0; i < 1000; ++i) hsm.dispatch(Event::with(script[i % 8], i));
    allocations = scope.allocations();
  }
  CHECK(allocations == 0);
  // The run did exercise what the claim is about.
  CHECK(hsm.transition_count() > 500);
  CHECK(hsm.queue_overflow_count() > 100);
  CHECK(machine.trace_records > 1000);
  CHECK(hsm.handler_error_count() == 0);
}
