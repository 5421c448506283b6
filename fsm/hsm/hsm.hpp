#pragma once
// Hierarchical state machine in the style of QP/C++'s QHsm (src/qf/qep_hsm.cpp): a state is one
// handler that answers entry, exit, initial and ordinary events; an event goes to the innermost
// active state and climbs to its parents while unhandled; transitions exit up to the least common
// ancestor and enter down to the target, then follow initial transitions.
//
// Unlike QP the structure (parent, initial target) is a static table rather than something the
// handler answers, so that start() can prove the machine sound before the first event: parent
// chains acyclic and within the depth bound, initial targets strictly inside their state.
//
// Transition semantics (the same as QP's, which the golden-trace test checks):
//   - the handler runs first (its action precedes every exit, as in QP);
//   - the active configuration is exited from the innermost state up to the handling state;
//   - target == handling state: self-transition, the state is exited and re-entered;
//   - target is an ancestor of the handling state: exit up to, not including, the target (a local
//     transition: the target stays active and is not re-entered), then its initial transition;
//   - target is a descendant of the handling state: the handling state is not exited;
//   - otherwise exit up to the least common ancestor and enter down to the target;
//   - finally the target's initial transitions are followed down to a state without one.
//   - a transition to history (Reply::transition_to_history) goes to the innermost state that was
//     active when the composite state was last exited (QP's deep history, qhsm_tran_hist), or to
//     the composite and its initial transitions when it was never exited; the entries taken on
//     the way see entering_by_history() true, so that they can keep the progress they had.
//
// Run to completion: an event, its exit/entry chain and the initial drills finish before the next
// event starts. Events posted by handlers go to a fixed-capacity FIFO processed after the current
// event; a full queue refuses the post (EventOutcome::queue_full, counted).
//
// Memory: everything is sized by HsmOptions and reserved by start(); dispatch() and post() never
// allocate. The state table is the caller's and must outlive the machine (normally a static
// constexpr array).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

using StateId = std::uint16_t;
using Signal = std::int32_t;

// The implicit root (QP's QHsm::top): the parent of every top-level state; ignores every event.
constexpr StateId kTop = 0xFFFF;
// A state without an initial transition.
constexpr StateId kNoInitial = kTop;
// Largest number of states a table may hold (kTop is reserved).
constexpr std::size_t kMaxStates = 0xFFFE;

// Reserved signals the machine sends to handlers; user signals are >= kFirstUserSignal.
constexpr Signal kSignalEntry = -1;
constexpr Signal kSignalExit = -2;
constexpr Signal kSignalInit = -3;
constexpr Signal kFirstUserSignal = 0;

// Bytes of POD payload an event carries (a pose, a keyframe id and a reason code fit).
constexpr std::size_t kEventPayloadBytes = 32;

struct Event {
  Signal signal = kFirstUserSignal;
  alignas(8) unsigned char payload[kEventPayloadBytes] = {};

  static Event of(Signal signal_value) {
    Event event;
    event.signal = signal_value;
    return event;
  }
  // An event carrying a trivially copyable value of at most kEventPayloadBytes.
  template <typename T>
  static Event with(Signal signal_value, const T& value) {
    static_assert(std::is_trivially_copyable<T>::value, "event payloads are plain data");
    static_assert(sizeof(T) <= kEventPayloadBytes, "event payload too large");
    Event event = of(signal_value);
    std::memcpy(event.payload, &value, sizeof(T));
    return event;
  }
  template <typename T>
  T payload_as() const {
    static_assert(std::is_trivially_copyable<T>::value, "event payloads are plain data");
    static_assert(sizeof(T) <= kEventPayloadBytes, "event payload too large");
    T value;
    std::memcpy(&value, payload, sizeof(T));
    return value;
  }
};

// What a handler answers. For entry, exit and init signals only handled/unhandled are allowed; a
// transition there is a handler error (counted and traced, then ignored), as QP forbids it too.
struct Reply {
  enum class Kind : std::uint8_t { unhandled, handled, transition };
  Kind kind = Kind::unhandled;
  StateId target = kTop;
  const char* reason = "";
  bool to_history = false;  // target is a composite with deep history: go to its last leaf

  // The event climbs to the parent state.
  static Reply unhandled() { return Reply{}; }
  static Reply handled() { return Reply{Kind::handled, kTop, ""}; }
  // `reason` must be a string literal (or otherwise outlive the machine): it is stored as a
  // pointer in the transition log, never copied.
  static Reply transition_to(StateId target_state, const char* reason_literal = "") {
    return Reply{Kind::transition, target_state, reason_literal == nullptr ? "" : reason_literal,
                 false};
  }
  // To the innermost state active when `composite` (a state with deep_history) was last exited.
  static Reply transition_to_history(StateId composite, const char* reason_literal = "") {
    Reply reply = transition_to(composite, reason_literal);
    reply.to_history = true;
    return reply;
  }
};

// One handler per state; `context` is the owner given to the machine.
using Handler = Reply (*)(void* context, const Event& event);

struct StateSpec {
  const char* name = "";
  StateId parent = kTop;         // kTop for a top-level state
  StateId initial = kNoInitial;  // a strict descendant, or kNoInitial
  Handler handler = nullptr;     // nullptr: the state handles nothing itself
  // The machine remembers the innermost active state when this state is exited, for
  // Reply::transition_to_history. At most kMaxHistoryStates states of a table may have it.
  bool deep_history = false;
};

constexpr std::size_t kMaxHistoryStates = 8;

// Adapts a member function `Reply Owner::fn(const Event&)` to a Handler, the machine's context
// being the Owner: StateSpec{"idle", kTop, kNoInitial, &member_handler<&Robot::idle>}.
template <typename MemberPointer>
struct MemberHandlerOwner;
template <typename Owner>
struct MemberHandlerOwner<Reply (Owner::*)(const Event&)> {
  using type = Owner;
};
template <auto Method>
Reply member_handler(void* context, const Event& event) {
  using Owner = typename MemberHandlerOwner<decltype(Method)>::type;
  return (static_cast<Owner*>(context)->*Method)(event);
}

struct HsmOptions {
  // Deepest nesting allowed; a top-level state has depth 1. Sizes the transition path arrays.
  std::size_t max_nesting_depth = 8;  // levels, 1..64
  // Events handlers may post while an event is being processed.
  std::size_t event_queue_capacity = 16;  // events, 1..4096
  // Work limit: posted events processed by one dispatch()/process_pending() call; the rest stay
  // queued for the next call (a handler pair posting to each other cannot hang the tick).
  std::size_t max_events_per_dispatch = 64;  // events, 1..65536

  Status validate() const;
};

enum class TraceKind : std::uint8_t {
  entry,           // state entered
  exit,            // state exited
  init,            // state's initial transition taken (state == kTop: the machine's own)
  handled,         // event consumed by `state` without a transition
  transition,      // event made `state` take a transition to `target` for `reason`
  ignored,         // event reached the top unhandled
  queue_overflow,  // posting `signal` was refused: queue full
  handler_error,   // a handler broke the protocol (transition on entry/exit/init, bad target)
};
const char* to_string(TraceKind kind);

struct TraceRecord {
  TraceKind kind = TraceKind::entry;
  StateId state = kTop;
  Signal signal = kFirstUserSignal;
  StateId target = kTop;
  const char* reason = "";
};
// A plain callback (no capture, no allocation): called synchronously for every record.
using TraceHook = void (*)(void* context, const TraceRecord& record);

enum class EventOutcome : std::uint8_t {
  handled,          // consumed without a transition
  transitioned,     // consumed with a transition
  ignored,          // no state handled it
  queued,           // posted (or dispatched re-entrantly): will be processed after the current one
  queue_full,       // refused: the queue is at capacity
  not_started,      // start() has not succeeded
  reserved_signal,  // signal < kFirstUserSignal
  handler_error,    // the handler asked for a transition to a state outside the table
};
const char* to_string(EventOutcome outcome);

struct DispatchResult {
  EventOutcome outcome = EventOutcome::not_started;  // of the dispatched event itself
  std::size_t posted_processed = 0;                  // queued events processed by this call
  bool work_limit_reached = false;                   // queued events remain (see pending_events)
};

struct TransitionRecord {
  Signal signal = kFirstUserSignal;
  StateId source = kTop;  // the state whose handler took the transition
  StateId from = kTop;    // innermost active state before
  StateId to = kTop;      // innermost active state after (initial drills included)
  const char* reason = "";
};

class Hsm {
 public:
  // `states` must outlive the machine. `initial_state` is the target of the machine's initial
  // transition; `context` is passed to every handler.
  Hsm(const StateSpec* states, std::size_t state_count, StateId initial_state, void* context,
      const HsmOptions& options = HsmOptions());
  Hsm(const Hsm&) = delete;
  Hsm& operator=(const Hsm&) = delete;

  static std::size_t bytes_required(const HsmOptions& options);

  void set_trace_hook(TraceHook hook, void* hook_context);

  // Validates options and table, reserves storage, then takes the initial transition (tracing
  // top INIT, the entries and the initial drills) and processes events posted meanwhile.
  Status start();

  // Processes `event` to completion, then the queued events (up to the work limit). Called from
  // inside a handler it queues the event instead (outcome queued or queue_full).
  DispatchResult dispatch(const Event& event);
  // Queues an event for processing after the current one (or at the next dispatch).
  EventOutcome post(const Event& event);
  // Processes queued events up to the work limit; returns how many. Does nothing re-entrantly.
  std::size_t process_pending();

  // True when `state` is the innermost active state or one of its ancestors (false for kTop,
  // which is not a state of the table, and before start()).
  bool is_in(StateId state) const;
  StateId current_state() const { return current_; }
  bool started() const { return started_; }
  // True while the entries and initial drills of a transition to history run.
  bool entering_by_history() const { return entering_by_history_; }
  // The innermost state recorded when `composite` was last exited (kTop: never exited, or not a
  // state with deep history).
  StateId history_of(StateId composite) const;
  const char* name_of(StateId state) const;
  std::size_t state_count() const { return state_count_; }

  std::size_t pending_events() const { return queue_count_; }
  std::uint64_t queue_overflow_count() const { return queue_overflows_; }
  std::uint64_t handler_error_count() const { return handler_errors_; }
  std::uint64_t transition_count() const { return transitions_; }
  const TransitionRecord& last_transition() const { return last_transition_; }

 private:
  StateId parent_of(StateId state) const { return states_[state].parent; }
  std::size_t depth_of(StateId state) const;
  bool is_strict_ancestor(StateId ancestor, StateId state) const;
  StateId least_common_ancestor(StateId a, StateId b) const;
  Status validate_table() const;

  EventOutcome process(const Event& event);
  std::size_t drain();
  void take_transition(StateId source, const Reply& reply, Signal signal);
  void enter_down_to(StateId ancestor, StateId target);
  void enter(StateId state);
  void exit(StateId state);
  void drill_initial();
  void call_reserved(StateId state, const Event& event);
  void trace(TraceKind kind, StateId state, Signal signal, StateId target = kTop,
             const char* reason = "");

  const StateSpec* states_;
  std::size_t state_count_;
  StateId initial_state_;
  void* context_;
  HsmOptions options_;

  TraceHook trace_hook_ = nullptr;
  void* trace_context_ = nullptr;

  bool started_ = false;
  bool dispatching_ = false;
  bool entering_by_history_ = false;
  StateId current_ = kTop;

  // Deep history: the states that have it (in table order) and their last active leaf.
  StateId history_state_[kMaxHistoryStates] = {};
  StateId history_leaf_[kMaxHistoryStates] = {};
  std::size_t history_count_ = 0;

  FixedVector<StateId> path_;  // entry path scratch, capacity max_nesting_depth
  FixedVector<Event> queue_;   // ring buffer storage, size event_queue_capacity
  std::size_t queue_head_ = 0;
  std::size_t queue_count_ = 0;

  std::uint64_t queue_overflows_ = 0;
  std::uint64_t handler_errors_ = 0;
  std::uint64_t transitions_ = 0;
  TransitionRecord last_transition_;
};

}  // namespace sae::fsm
