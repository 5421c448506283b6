#include "fsm/hsm/hsm.hpp"

#include <string>

#include "hal/support/enum_name.hpp"

namespace sae::fsm {

namespace {

const Event kEntryEvent = Event::of(kSignalEntry);
const Event kExitEvent = Event::of(kSignalExit);
const Event kInitEvent = Event::of(kSignalInit);

std::string describe(const StateSpec* states, std::size_t index) {
  const char* name = states[index].name;
  return std::string("state '") + (name == nullptr ? "?" : name) + "' (index " +
         std::to_string(index) + ")";
}

}  // namespace

const char* to_string(TraceKind kind) {
  return enum_name(kind, {"ENTRY", "EXIT", "INIT", "handled", "transition", "ignored",
                          "queue_overflow", "handler_error"});
}

const char* to_string(EventOutcome outcome) {
  return enum_name(outcome, {"handled", "transitioned", "ignored", "queued", "queue_full",
                             "not_started", "reserved_signal", "handler_error"});
}

Status HsmOptions::validate() const {
  ValidationReport report("HsmOptions");
  report.require_range("max_nesting_depth", static_cast<double>(max_nesting_depth), 1, 64,
                       "levels");
  report.require_range("event_queue_capacity", static_cast<double>(event_queue_capacity), 1, 4096,
                       "events");
  report.require_range("max_events_per_dispatch", static_cast<double>(max_events_per_dispatch), 1,
                       65536, "events");
  return report.status();
}

Hsm::Hsm(const StateSpec* states, std::size_t state_count, StateId initial_state, void* context,
         const HsmOptions& options)
    : states_(states),
      state_count_(state_count),
      initial_state_(initial_state),
      context_(context),
      options_(options) {}

std::size_t Hsm::bytes_required(const HsmOptions& options) {
  return FixedVector<StateId>::bytes_for(options.max_nesting_depth) +
         FixedVector<Event>::bytes_for(options.event_queue_capacity);
}

void Hsm::set_trace_hook(TraceHook hook, void* hook_context) {
  trace_hook_ = hook;
  trace_context_ = hook_context;
}

std::size_t Hsm::depth_of(StateId state) const {
  std::size_t depth = 0;
  for (StateId s = state; s != kTop; s = parent_of(s)) ++depth;
  return depth;
}

bool Hsm::is_strict_ancestor(StateId ancestor, StateId state) const {
  for (StateId s = parent_of(state); s != kTop; s = parent_of(s))
    if (s == ancestor) return true;
  return false;
}

StateId Hsm::least_common_ancestor(StateId a, StateId b) const {
  std::size_t depth_a = depth_of(a), depth_b = depth_of(b);
  while (depth_a > depth_b) {
    a = parent_of(a);
    --depth_a;
  }
  while (depth_b > depth_a) {
    b = parent_of(b);
    --depth_b;
  }
  while (a != b) {
    a = parent_of(a);
    b = parent_of(b);
  }
  return a;
}

Status Hsm::validate_table() const {
  if (states_ == nullptr || state_count_ == 0)
    return Status::error("hsm: the state table is empty");
  if (state_count_ > kMaxStates)
    return Status::error("hsm: the state table holds " + std::to_string(state_count_) +
                         " states; at most " + std::to_string(kMaxStates) + " are allowed");
  std::string problems;
  auto add = [&problems](const std::string& problem) {
    if (!problems.empty()) problems += "; ";
    problems += problem;
  };
  // Parents first: the chain walks below rely on every parent being an index or kTop.
  bool parents_in_range = true;
  for (std::size_t i = 0; i < state_count_; ++i) {
    const StateSpec& spec = states_[i];
    if (spec.name == nullptr || spec.name[0] == '\0')
      add("state index " + std::to_string(i) + " has no name");
    if (spec.parent != kTop && spec.parent >= state_count_) {
      add(describe(states_, i) + " names parent index " + std::to_string(spec.parent) +
          ", outside the table of " + std::to_string(state_count_) + " states");
      parents_in_range = false;
    }
  }
  if (!parents_in_range) return Status::error("hsm: " + problems);

  bool chains_sound = true;
  for (std::size_t i = 0; i < state_count_; ++i) {
    // A chain longer than the table must revisit a state: a cycle.
    std::size_t steps = 0;
    StateId s = static_cast<StateId>(i);
    while (s != kTop && steps <= state_count_) {
      s = parent_of(s);
      ++steps;
    }
    if (s != kTop) {
      add(describe(states_, i) + " has a cyclic parent chain");
      chains_sound = false;
    } else if (steps > options_.max_nesting_depth) {
      add(describe(states_, i) + " is nested " + std::to_string(steps) +
          " levels deep; max_nesting_depth is " + std::to_string(options_.max_nesting_depth));
      chains_sound = false;
    }
  }
  if (!chains_sound) return Status::error("hsm: " + problems);

  for (std::size_t i = 0; i < state_count_; ++i) {
    const StateId initial = states_[i].initial;
    if (initial == kNoInitial) continue;
    if (initial >= state_count_) {
      add(describe(states_, i) + " has initial target index " + std::to_string(initial) +
          ", outside the table");
    } else if (!is_strict_ancestor(static_cast<StateId>(i), initial)) {
      add(describe(states_, i) + " has initial target " + describe(states_, initial) +
          ", which is not one of its substates");
    }
  }
  std::size_t history_states = 0;
  for (std::size_t i = 0; i < state_count_; ++i) {
    if (!states_[i].deep_history) continue;
    ++history_states;
    bool has_substate = false;
    for (std::size_t j = 0; j < state_count_ && !has_substate; ++j)
      has_substate = states_[j].parent == i;
    if (!has_substate) add(describe(states_, i) + " has deep history but no substates to remember");
  }
  if (history_states > kMaxHistoryStates)
    add(std::to_string(history_states) + " states have deep history; at most " +
        std::to_string(kMaxHistoryStates) + " may");
  if (initial_state_ >= state_count_)
    add("the machine's initial state index " + std::to_string(initial_state_) +
        " is outside the table of " + std::to_string(state_count_) + " states");
  if (!problems.empty()) return Status::error("hsm: " + problems);
  return Status::ok();
}

Status Hsm::start() {
  if (started_) return Status::error("hsm: start() called twice");
  const Status options_status = options_.validate();
  if (!options_status) return options_status;
  const Status table_status = validate_table();
  if (!table_status) return table_status;

  path_.reserve_capacity(options_.max_nesting_depth);
  queue_.reserve_capacity(options_.event_queue_capacity);
  queue_.resize(options_.event_queue_capacity);
  queue_head_ = 0;
  queue_count_ = 0;

  history_count_ = 0;
  for (std::size_t i = 0; i < state_count_; ++i) {
    if (!states_[i].deep_history) continue;
    history_state_[history_count_] = static_cast<StateId>(i);
    history_leaf_[history_count_] = kTop;
    ++history_count_;
  }

  started_ = true;
  dispatching_ = true;
  trace(TraceKind::init, kTop, kSignalInit);
  enter_down_to(kTop, initial_state_);
  current_ = initial_state_;
  drill_initial();
  drain();
  dispatching_ = false;
  return Status::ok();
}

DispatchResult Hsm::dispatch(const Event& event) {
  DispatchResult result;
  if (!started_) return result;
  if (event.signal < kFirstUserSignal) {
    result.outcome = EventOutcome::reserved_signal;
    return result;
  }
  if (dispatching_) {
    result.outcome = post(event);
    return result;
  }
  dispatching_ = true;
  result.outcome = process(event);
  result.posted_processed = drain();
  result.work_limit_reached = queue_count_ > 0;
  dispatching_ = false;
  return result;
}

EventOutcome Hsm::post(const Event& event) {
  if (!started_) return EventOutcome::not_started;
  if (event.signal < kFirstUserSignal) return EventOutcome::reserved_signal;
  if (queue_count_ >= queue_.size()) {
    ++queue_overflows_;
    trace(TraceKind::queue_overflow, current_, event.signal);
    return EventOutcome::queue_full;
  }
  queue_[(queue_head_ + queue_count_) % queue_.size()] = event;
  ++queue_count_;
  return EventOutcome::queued;
}

std::size_t Hsm::process_pending() {
  if (!started_ || dispatching_) return 0;
  dispatching_ = true;
  const std::size_t processed = drain();
  dispatching_ = false;
  return processed;
}

std::size_t Hsm::drain() {
  std::size_t processed = 0;
  while (queue_count_ > 0 && processed < options_.max_events_per_dispatch) {
    // Copied out first: the handlers may post into the slot being freed.
    const Event event = queue_[queue_head_];
    queue_head_ = (queue_head_ + 1) % queue_.size();
    --queue_count_;
    process(event);
    ++processed;
  }
  return processed;
}

bool Hsm::is_in(StateId state) const {
  if (!started_) return false;
  for (StateId s = current_; s != kTop; s = parent_of(s))
    if (s == state) return true;
  return false;
}

StateId Hsm::history_of(StateId composite) const {
  for (std::size_t i = 0; i < history_count_; ++i)
    if (history_state_[i] == composite) return history_leaf_[i];
  return kTop;
}

const char* Hsm::name_of(StateId state) const {
  if (state == kTop) return "top";
  if (states_ == nullptr || state >= state_count_ || states_[state].name == nullptr) return "?";
  return states_[state].name;
}

EventOutcome Hsm::process(const Event& event) {
  StateId source = current_;
  Reply reply;
  for (; source != kTop; source = parent_of(source)) {
    const Handler handler = states_[source].handler;
    if (handler == nullptr) continue;
    reply = handler(context_, event);
    if (reply.kind != Reply::Kind::unhandled) break;
  }
  if (source == kTop) {
    trace(TraceKind::ignored, kTop, event.signal);
    return EventOutcome::ignored;
  }
  if (reply.kind == Reply::Kind::handled) {
    trace(TraceKind::handled, source, event.signal);
    return EventOutcome::handled;
  }
  if (reply.target >= state_count_ || (reply.to_history && !states_[reply.target].deep_history)) {
    ++handler_errors_;
    trace(TraceKind::handler_error, source, event.signal, reply.target, reply.reason);
    return EventOutcome::handler_error;
  }
  trace(TraceKind::transition, source, event.signal, reply.target, reply.reason);
  take_transition(source, reply, event.signal);
  return EventOutcome::transitioned;
}

void Hsm::take_transition(StateId source, const Reply& reply, Signal signal) {
  const StateId from = current_;
  StateId target = reply.target;
  if (reply.to_history) {
    const StateId leaf = history_of(reply.target);
    if (leaf != kTop) target = leaf;
    entering_by_history_ = true;
  }
  for (StateId s = current_; s != source; s = parent_of(s)) exit(s);

  if (target == source) {
    exit(source);
    enter(source);
  } else if (is_strict_ancestor(target, source)) {
    for (StateId s = source; s != target; s = parent_of(s)) exit(s);
  } else if (is_strict_ancestor(source, target)) {
    enter_down_to(source, target);
  } else {
    const StateId ancestor = least_common_ancestor(source, target);
    for (StateId s = source; s != ancestor; s = parent_of(s)) exit(s);
    enter_down_to(ancestor, target);
  }
  current_ = target;
  drill_initial();
  entering_by_history_ = false;

  ++transitions_;
  last_transition_.signal = signal;
  last_transition_.source = source;
  last_transition_.from = from;
  last_transition_.to = current_;
  last_transition_.reason = reply.reason;
}

void Hsm::enter_down_to(StateId ancestor, StateId target) {
  // Depth was validated at start(), so the path always fits.
  path_.clear();
  for (StateId s = target; s != ancestor; s = parent_of(s)) path_.push_back(s);
  for (std::size_t i = path_.size(); i > 0; --i) enter(path_[i - 1]);
}

void Hsm::enter(StateId state) {
  trace(TraceKind::entry, state, kSignalEntry);
  call_reserved(state, kEntryEvent);
}

void Hsm::exit(StateId state) {
  trace(TraceKind::exit, state, kSignalExit);
  call_reserved(state, kExitEvent);
  // current_ is still the innermost state of the configuration being left: exits run first.
  if (states_[state].deep_history)
    for (std::size_t i = 0; i < history_count_; ++i)
      if (history_state_[i] == state) history_leaf_[i] = current_;
}

void Hsm::drill_initial() {
  // Each initial target is strictly deeper (validated), so this ends within the depth bound.
  while (states_[current_].initial != kNoInitial) {
    const StateId target = states_[current_].initial;
    trace(TraceKind::init, current_, kSignalInit, target);
    call_reserved(current_, kInitEvent);
    enter_down_to(current_, target);
    current_ = target;
  }
}

void Hsm::call_reserved(StateId state, const Event& event) {
  const Handler handler = states_[state].handler;
  if (handler == nullptr) return;
  const Reply reply = handler(context_, event);
  if (reply.kind == Reply::Kind::transition) {
    ++handler_errors_;
    trace(TraceKind::handler_error, state, event.signal, reply.target, reply.reason);
  }
}

void Hsm::trace(TraceKind kind, StateId state, Signal signal, StateId target, const char* reason) {
  if (trace_hook_ == nullptr) return;
  TraceRecord record;
  record.kind = kind;
  record.state = state;
  record.signal = signal;
  record.target = target;
  record.reason = reason;
  trace_hook_(trace_context_, record);
}

}  // namespace sae::fsm
