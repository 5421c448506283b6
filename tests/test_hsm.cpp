// Tests of the hierarchical state machine framework (fsm/hsm/hsm.hpp).
//
// The golden trace uses Samek's canonical test machine "qhsmtst" (PSiCC2, ch. 2; QP/C++
// examples/workstation/qhsmtst): states s{s1{s11}, s2{s21{s211}}}, events A..I, a guard flag foo.
// The expected trace below was written by hand from the state chart and the QP transition rules
// (handler action first, exit up to the handling state, local transitions to ancestors and
// descendants, self-transitions exit and re-enter, then initial drills); it was not recorded from
// this implementation.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "fsm/hsm/hsm.hpp"
#include "hal/support/random.hpp"

using sae::fsm::Event;
using sae::fsm::EventOutcome;
using sae::fsm::Hsm;
using sae::fsm::HsmOptions;
using sae::fsm::kNoInitial;
using sae::fsm::kTop;
using sae::fsm::Reply;
using sae::fsm::Signal;
using sae::fsm::StateId;
using sae::fsm::StateSpec;
using sae::fsm::TraceKind;
using sae::fsm::TraceRecord;

namespace {

// Formats trace records the way QP's qhsmtst prints them: "s1-ENTRY;", "s21-A;", "top-INIT;".
// Ignored events print nothing (QP prints nothing for them either); they are counted instead.
struct TraceText {
  const Hsm* machine = nullptr;
  const char* const* signal_names = nullptr;
  std::string text;
  int ignored = 0;
  int overflows = 0;
  int handler_errors = 0;
  std::vector<const char*> reasons;

  static void hook(void* context, const TraceRecord& record) {
    auto* self = static_cast<TraceText*>(context);
    const std::string name = self->machine->name_of(record.state);
    switch (record.kind) {
      case TraceKind::entry:
        self->text += name + "-ENTRY;";
        break;
      case TraceKind::exit:
        self->text += name + "-EXIT;";
        break;
      case TraceKind::init:
        self->text += name + "-INIT;";
        break;
      case TraceKind::handled:
        self->text += name + "-" + self->signal_names[record.signal] + ";";
        break;
      case TraceKind::transition:
        self->text += name + "-" + self->signal_names[record.signal] + ";";
        self->reasons.push_back(record.reason);
        break;
      case TraceKind::ignored:
        ++self->ignored;
        break;
      case TraceKind::queue_overflow:
        ++self->overflows;
        break;
      case TraceKind::handler_error:
        ++self->handler_errors;
        break;
    }
  }
  std::string take() {
    std::string out;
    out.swap(text);
    return out;
  }
};

// ---------------------------------------------------------------------------------------------
// Samek's qhsmtst.
enum QSignal : Signal { A, B, C, D, E, F, G, H, I };
const char* const kQSignalNames[] = {"A", "B", "C", "D", "E", "F", "G", "H", "I"};

class QHsmTst {
 public:
  enum : StateId { s, s1, s11, s2, s21, s211 };

  QHsmTst() : machine_(kStates, 6, s2, this) {
    trace_.machine = &machine_;
    trace_.signal_names = kQSignalNames;
    machine_.set_trace_hook(&TraceText::hook, &trace_);
  }
  Hsm& machine() { return machine_; }
  TraceText& trace() { return trace_; }
  // Dispatches one event and returns the trace it produced.
  std::string run(QSignal signal) {
    machine_.dispatch(Event::of(signal));
    return trace_.take();
  }

 private:
  Reply on_s(const Event& e) {
    switch (e.signal) {
      case I:
        if (foo_) {
          foo_ = false;
          return Reply::handled();
        }
        return Reply::unhandled();
      case E:
        return Reply::transition_to(s11, "s-E");
    }
    return Reply::unhandled();
  }
  Reply on_s1(const Event& e) {
    switch (e.signal) {
      case A:
        return Reply::transition_to(s1, "s1-A");
      case B:
        return Reply::transition_to(s11, "s1-B");
      case C:
        return Reply::transition_to(s2, "s1-C");
      case D:
        if (!foo_) {
          foo_ = true;
          return Reply::transition_to(s, "s1-D");
        }
        return Reply::unhandled();
      case F:
        return Reply::transition_to(s211, "s1-F");
      case I:
        return Reply::handled();
    }
    return Reply::unhandled();
  }
  Reply on_s11(const Event& e) {
    switch (e.signal) {
      case D:
        if (foo_) {
          foo_ = false;
          return Reply::transition_to(s1, "s11-D");
        }
        return Reply::unhandled();
      case G:
        return Reply::transition_to(s211, "s11-G");
      case H:
        return Reply::transition_to(s, "s11-H");
    }
    return Reply::unhandled();
  }
  Reply on_s2(const Event& e) {
    switch (e.signal) {
      case C:
        return Reply::transition_to(s1, "s2-C");
      case F:
        return Reply::transition_to(s11, "s2-F");
      case I:
        if (!foo_) {
          foo_ = true;
          return Reply::handled();
        }
        return Reply::unhandled();
    }
    return Reply::unhandled();
  }
  Reply on_s21(const Event& e) {
    switch (e.signal) {
      case A:
        return Reply::transition_to(s21, "s21-A");
      case B:
        return Reply::transition_to(s211, "s21-B");
      case G:
        return Reply::transition_to(s1, "s21-G");
    }
    return Reply::unhandled();
  }
  Reply on_s211(const Event& e) {
    switch (e.signal) {
      case D:
        return Reply::transition_to(s21, "s211-D");
      case H:
        return Reply::transition_to(s, "s211-H");
    }
    return Reply::unhandled();
  }

  static constexpr StateSpec kStates[] = {
      {"s", kTop, s11, &sae::fsm::member_handler<&QHsmTst::on_s>},
      {"s1", s, s11, &sae::fsm::member_handler<&QHsmTst::on_s1>},
      {"s11", s1, kNoInitial, &sae::fsm::member_handler<&QHsmTst::on_s11>},
      {"s2", s, s211, &sae::fsm::member_handler<&QHsmTst::on_s2>},
      {"s21", s2, s211, &sae::fsm::member_handler<&QHsmTst::on_s21>},
      {"s211", s21, kNoInitial, &sae::fsm::member_handler<&QHsmTst::on_s211>},
  };

  bool foo_ = false;  // the top initial transition's action sets foo = 0
  Hsm machine_;
  TraceText trace_;
};

// ---------------------------------------------------------------------------------------------
// A scripted machine for the structural tests: each state's handler looks its replies up in a
// rule list, so a test states its chart as data.
struct Rule {
  StateId state;
  Signal signal;
  Reply reply;
};

class Scripted {
 public:
  static constexpr std::size_t kMaxStates = 16;

  std::vector<Rule> rules;
  std::vector<StateSpec> states;
  TraceText trace;
  std::vector<Event> to_post_on_entry;  // posted by the entry action of `post_on_entry_state`
  StateId post_on_entry_state = kTop;
  Hsm* machine = nullptr;
  std::vector<EventOutcome> post_outcomes;

  Reply handle(StateId state, const Event& e) {
    if (e.signal == sae::fsm::kSignalEntry && state == post_on_entry_state)
      for (const Event& p : to_post_on_entry) post_outcomes.push_back(machine->post(p));
    for (const Rule& rule : rules)
      if (rule.state == state && rule.signal == e.signal) return rule.reply;
    return Reply::unhandled();
  }
};

template <StateId S>
Reply scripted_handler(void* context, const Event& e) {
  return static_cast<Scripted*>(context)->handle(S, e);
}

template <std::size_t... Is>
constexpr sae::fsm::Handler handler_at(std::size_t i, std::index_sequence<Is...>) {
  constexpr sae::fsm::Handler table[] = {&scripted_handler<static_cast<StateId>(Is)>...};
  return table[i];
}

sae::fsm::Handler handler_for(StateId id) {
  return handler_at(id, std::make_index_sequence<Scripted::kMaxStates>());
}

StateSpec spec(const char* name, StateId parent, StateId initial, StateId self) {
  return StateSpec{name, parent, initial, handler_for(self)};
}

enum Sig : Signal { X, Y, Z, P, Q };
const char* const kSigNames[] = {"X", "Y", "Z", "P", "Q"};

// Two branches, each five levels deep under a common top-level state r:
// r{ a{ b{ c{ d }}}}, r{ p{ q{ w{ v }}}}
enum : StateId { r, a, b, c, d, p, q, w, v };

Scripted deep_machine() {
  Scripted m;
  m.states = {
      spec("r", kTop, kNoInitial, r), spec("a", r, kNoInitial, a), spec("b", a, kNoInitial, b),
      spec("c", b, kNoInitial, c),    spec("d", c, kNoInitial, d), spec("p", r, kNoInitial, p),
      spec("q", p, kNoInitial, q),    spec("w", q, kNoInitial, w), spec("v", w, kNoInitial, v)};
  m.trace.signal_names = kSigNames;
  return m;
}

void attach(Scripted& m, Hsm& machine) {
  m.machine = &machine;
  m.trace.machine = &machine;
  machine.set_trace_hook(&TraceText::hook, &m.trace);
}

}  // namespace

TEST_CASE("qhsmtst golden trace (Samek's canonical test machine)") {
  QHsmTst t;
  REQUIRE(t.machine().start().is_ok());
  // top initial -> s2: enter s, s2; s2's initial -> s211: enter s21, s211.
  CHECK(t.trace().take() == "top-INIT;s-ENTRY;s2-ENTRY;s2-INIT;s21-ENTRY;s211-ENTRY;");
  CHECK(t.machine().current_state() == QHsmTst::s211);

  // A in s211: s21 takes A -> s21 (self): exit s211, s21; enter s21; s21-INIT -> s211.
  CHECK(t.run(A) == "s21-A;s211-EXIT;s21-EXIT;s21-ENTRY;s21-INIT;s211-ENTRY;");
  // B: s21 takes B -> s211 (its substate): exit s211 up to s21, s21 stays, enter s211.
  CHECK(t.run(B) == "s21-B;s211-EXIT;s211-ENTRY;");
  // D: s211 takes D -> s21 (its parent, local): exit s211 only, then s21-INIT -> s211.
  CHECK(t.run(D) == "s211-D;s211-EXIT;s21-INIT;s211-ENTRY;");
  // E: s takes E -> s11: exit s211, s21, s2 (up to s); s stays; enter s1, s11.
  CHECK(t.run(E) == "s-E;s211-EXIT;s21-EXIT;s2-EXIT;s1-ENTRY;s11-ENTRY;");
  // I in s11: s11 passes, s1 handles it internally.
  CHECK(t.run(I) == "s1-I;");
  // F: s1 takes F -> s211: exit s11, s1; enter s2, s21, s211 (a leaf: no drill).
  CHECK(t.run(F) == "s1-F;s11-EXIT;s1-EXIT;s2-ENTRY;s21-ENTRY;s211-ENTRY;");
  // I in s211 with foo = 0: s2's guard [!foo] holds; foo := 1.
  CHECK(t.run(I) == "s2-I;");
  // I again, foo = 1: s2 passes, s's guard [foo] holds; foo := 0.
  CHECK(t.run(I) == "s-I;");
  // F: s2 takes F -> s11: exit s211, s21, s2; enter s1, s11.
  CHECK(t.run(F) == "s2-F;s211-EXIT;s21-EXIT;s2-EXIT;s1-ENTRY;s11-ENTRY;");
  // A: s1 takes A -> s1 (self): exit s11, s1; enter s1; s1-INIT -> s11.
  CHECK(t.run(A) == "s1-A;s11-EXIT;s1-EXIT;s1-ENTRY;s1-INIT;s11-ENTRY;");
  // B: s1 takes B -> s11 (its substate): exit s11; enter s11.
  CHECK(t.run(B) == "s1-B;s11-EXIT;s11-ENTRY;");
  // D with foo = 0: s11's guard fails, s1's [!foo] holds (foo := 1), target s is s1's parent:
  // exit s11, s1; s stays; s-INIT -> s11: enter s1, s11.
  CHECK(t.run(D) == "s1-D;s11-EXIT;s1-EXIT;s-INIT;s1-ENTRY;s11-ENTRY;");
  // D with foo = 1: s11's guard holds (foo := 0), target s1 is its parent: exit s11;
  // s1-INIT -> s11.
  CHECK(t.run(D) == "s11-D;s11-EXIT;s1-INIT;s11-ENTRY;");
  // E in s11: s takes E -> s11: exit s11, s1; enter s1, s11.
  CHECK(t.run(E) == "s-E;s11-EXIT;s1-EXIT;s1-ENTRY;s11-ENTRY;");
  // G: s11 takes G -> s211: LCA s; exit s11, s1; enter s2, s21, s211.
  CHECK(t.run(G) == "s11-G;s11-EXIT;s1-EXIT;s2-ENTRY;s21-ENTRY;s211-ENTRY;");
  // H: s211 takes H -> s (ancestor, local): exit s211, s21, s2; s-INIT -> s11: enter s1, s11.
  CHECK(t.run(H) == "s211-H;s211-EXIT;s21-EXIT;s2-EXIT;s-INIT;s1-ENTRY;s11-ENTRY;");
  // H: s11 takes H -> s: exit s11, s1; s-INIT -> s11.
  CHECK(t.run(H) == "s11-H;s11-EXIT;s1-EXIT;s-INIT;s1-ENTRY;s11-ENTRY;");
  // C: s1 takes C -> s2: exit s11, s1; enter s2; s2-INIT -> s211: enter s21, s211.
  CHECK(t.run(C) == "s1-C;s11-EXIT;s1-EXIT;s2-ENTRY;s2-INIT;s21-ENTRY;s211-ENTRY;");
  // G: s21 takes G -> s1: exit s211 (up to s21), s21, s2; enter s1; s1-INIT -> s11.
  CHECK(t.run(G) == "s21-G;s211-EXIT;s21-EXIT;s2-EXIT;s1-ENTRY;s1-INIT;s11-ENTRY;");
  CHECK(t.run(C) == "s1-C;s11-EXIT;s1-EXIT;s2-ENTRY;s2-INIT;s21-ENTRY;s211-ENTRY;");
  // C: s2 takes C -> s1: exit s211, s21 (up to s2), s2; enter s1; s1-INIT -> s11.
  CHECK(t.run(C) == "s2-C;s211-EXIT;s21-EXIT;s2-EXIT;s1-ENTRY;s1-INIT;s11-ENTRY;");

  CHECK(t.machine().current_state() == QHsmTst::s11);
  CHECK(t.trace().ignored == 0);
  CHECK(t.trace().handler_errors == 0);
  // 21 events of which 3 (I, I, I) were internal: 18 transitions.
  CHECK(t.machine().transition_count() == 18);
  CHECK(t.trace().reasons.size() == 18);
  CHECK(std::string(t.machine().last_transition().reason) == "s2-C");
  CHECK(t.machine().last_transition().source == QHsmTst::s2);
  CHECK(t.machine().last_transition().from == QHsmTst::s211);
  CHECK(t.machine().last_transition().to == QHsmTst::s11);
}

TEST_CASE("entry and exit order across five levels, through the least common ancestor") {
  Scripted m = deep_machine();
  m.rules = {{d, X, Reply::transition_to(v, "d->v")}, {r, Y, Reply::transition_to(d, "r->d")}};
  Hsm machine(m.states.data(), m.states.size(), d, &m);
  attach(m, machine);
  REQUIRE(machine.start().is_ok());
  CHECK(m.trace.take() == "top-INIT;r-ENTRY;a-ENTRY;b-ENTRY;c-ENTRY;d-ENTRY;");

  // LCA of d and v is r: exit d..a innermost first, r stays, enter p..v outermost first.
  CHECK(machine.dispatch(Event::of(X)).outcome == EventOutcome::transitioned);
  CHECK(m.trace.take() == "d-X;d-EXIT;c-EXIT;b-EXIT;a-EXIT;p-ENTRY;q-ENTRY;w-ENTRY;v-ENTRY;");
  CHECK(machine.current_state() == v);

  // Y climbs from v to r (4 unhandled levels); r -> d: exit v..p up to r, enter a..d.
  CHECK(machine.dispatch(Event::of(Y)).outcome == EventOutcome::transitioned);
  CHECK(m.trace.take() == "r-Y;v-EXIT;w-EXIT;q-EXIT;p-EXIT;a-ENTRY;b-ENTRY;c-ENTRY;d-ENTRY;");
  CHECK(std::string(machine.last_transition().reason) == "r->d");
  CHECK(machine.last_transition().source == r);
  CHECK(machine.last_transition().from == v);
  CHECK(machine.last_transition().to == d);
}

TEST_CASE("initial transitions drill down, including a target two levels below") {
  Scripted m = deep_machine();
  m.states[r].initial = a;
  m.states[a].initial = c;  // skips b: QP allows any strict descendant
  m.states[c].initial = d;
  m.rules = {{d, X, Reply::transition_to(r, "back to r")}};
  Hsm machine(m.states.data(), m.states.size(), r, &m);
  attach(m, machine);
  REQUIRE(machine.start().is_ok());
  CHECK(m.trace.take() == "top-INIT;r-ENTRY;r-INIT;a-ENTRY;a-INIT;b-ENTRY;c-ENTRY;c-INIT;d-ENTRY;");
  CHECK(machine.current_state() == d);

  // d -> r (ancestor, local): exit d, c, b, a; r stays and drills again.
  machine.dispatch(Event::of(X));
  CHECK(m.trace.take() ==
        "d-X;d-EXIT;c-EXIT;b-EXIT;a-EXIT;r-INIT;a-ENTRY;a-INIT;b-ENTRY;c-ENTRY;c-INIT;d-ENTRY;");
  CHECK(machine.current_state() == d);
}

TEST_CASE("self-transitions exit and re-enter, on a leaf and on a composite") {
  Scripted m = deep_machine();
  m.states[b].initial = d;
  m.rules = {{d, X, Reply::transition_to(d, "leaf self")},
             {b, Y, Reply::transition_to(b, "composite self")}};
  Hsm machine(m.states.data(), m.states.size(), d, &m);
  attach(m, machine);
  REQUIRE(machine.start().is_ok());
  m.trace.take();

  machine.dispatch(Event::of(X));
  CHECK(m.trace.take() == "d-X;d-EXIT;d-ENTRY;");
  // Y is handled by b while d is active: exit d, c (up to b), then b itself, re-enter b, drill.
  machine.dispatch(Event::of(Y));
  CHECK(m.trace.take() == "b-Y;d-EXIT;c-EXIT;b-EXIT;b-ENTRY;b-INIT;c-ENTRY;d-ENTRY;");
  CHECK(machine.current_state() == d);
  CHECK(machine.transition_count() == 2);
}

TEST_CASE("an unhandled event climbs to its handler or is ignored at the top") {
  Scripted m = deep_machine();
  m.rules = {{a, X, Reply::handled()}};
  Hsm machine(m.states.data(), m.states.size(), d, &m);
  attach(m, machine);
  REQUIRE(machine.start().is_ok());
  m.trace.take();

  // X passes d, c, b and is consumed by a: no state change.
  CHECK(machine.dispatch(Event::of(X)).outcome == EventOutcome::handled);
  CHECK(m.trace.take() == "a-X;");
  // Z is handled by nobody: ignored, no exits or entries.
  CHECK(machine.dispatch(Event::of(Z)).outcome == EventOutcome::ignored);
  CHECK(m.trace.take().empty());
  CHECK(m.trace.ignored == 1);
  CHECK(machine.current_state() == d);
  CHECK(machine.transition_count() == 0);
}

TEST_CASE("is_in is true for the active state and all its ancestors only") {
  Scripted m = deep_machine();
  Hsm machine(m.states.data(), m.states.size(), d, &m);
  CHECK_FALSE(machine.is_in(d));  // before start nothing is active
  REQUIRE(machine.start().is_ok());
  for (StateId s : {r, a, b, c, d}) CHECK(machine.is_in(s));
  for (StateId s : {p, q, w, v}) CHECK_FALSE(machine.is_in(s));
  CHECK_FALSE(machine.is_in(kTop));
}

TEST_CASE("start() refuses a machine nested deeper than the bound and names the state") {
  Scripted m = deep_machine();  // d and v are at depth 5
  HsmOptions options;
  options.max_nesting_depth = 4;
  Hsm machine(m.states.data(), m.states.size(), a, &m, options);
  const sae::Status status = machine.start();
  REQUIRE_FALSE(status.is_ok());
  CHECK(status.message().find("'d' (index 4) is nested 5 levels deep") != std::string::npos);
  CHECK(status.message().find("'v' (index 8)") != std::string::npos);
  CHECK(status.message().find("max_nesting_depth is 4") != std::string::npos);
  CHECK_FALSE(machine.started());
  CHECK(machine.dispatch(Event::of(X)).outcome == EventOutcome::not_started);

  options.max_nesting_depth = 5;  // exactly deep enough
  Hsm deep_enough(m.states.data(), m.states.size(), d, &m, options);
  CHECK(deep_enough.start().is_ok());
}

TEST_CASE("start() refuses unsound tables with messages naming the state") {
  SECTION("cyclic parent chain") {
    Scripted m = deep_machine();
    m.states[a].parent = c;  // a -> c -> b -> a
    Hsm machine(m.states.data(), m.states.size(), r, &m);
    const sae::Status status = machine.start();
    REQUIRE_FALSE(status.is_ok());
    CHECK(status.message().find("'a' (index 1) has a cyclic parent chain") != std::string::npos);
  }
  SECTION("parent outside the table") {
    Scripted m = deep_machine();
    m.states[q].parent = 42;
    Hsm machine(m.states.data(), m.states.size(), r, &m);
    const sae::Status status = machine.start();
    REQUIRE_FALSE(status.is_ok());
    CHECK(status.message().find("'q' (index 6) names parent index 42") != std::string::npos);
  }
  SECTION("initial target that is not a substate") {
    Scripted m = deep_machine();
    m.states[a].initial = v;
    Hsm machine(m.states.data(), m.states.size(), r, &m);
    const sae::Status status = machine.start();
    REQUIRE_FALSE(status.is_ok());
    CHECK(status.message().find("'a' (index 1) has initial target state 'v'") != std::string::npos);
  }
  SECTION("initial target equal to the state itself") {
    Scripted m = deep_machine();
    m.states[c].initial = c;
    Hsm machine(m.states.data(), m.states.size(), r, &m);
    CHECK_FALSE(machine.start().is_ok());
  }
  SECTION("machine initial state outside the table, bad options, double start") {
    Scripted m = deep_machine();
    Hsm machine(m.states.data(), m.states.size(), 99, &m);
    CHECK(machine.start().message().find("initial state index 99") != std::string::npos);
    HsmOptions options;
    options.event_queue_capacity = 0;
    Hsm bad_options(m.states.data(), m.states.size(), r, &m, options);
    CHECK(bad_options.start().message().find("event_queue_capacity") != std::string::npos);
    Hsm twice(m.states.data(), m.states.size(), r, &m);
    CHECK(twice.start().is_ok());
    CHECK_FALSE(twice.start().is_ok());
  }
}

TEST_CASE("posted events run after the current transition completes; overflow is refused") {
  Scripted m = deep_machine();
  // Entering v posts P, Q, P, Q, P into a queue of 3: the last two are refused.
  m.post_on_entry_state = v;
  m.to_post_on_entry = {Event::of(P), Event::of(Q), Event::of(P), Event::of(Q), Event::of(P)};
  m.rules = {
      {d, X, Reply::transition_to(v, "go")}, {v, P, Reply::handled()}, {w, Q, Reply::handled()}};
  HsmOptions options;
  options.event_queue_capacity = 3;
  Hsm machine(m.states.data(), m.states.size(), d, &m, options);
  attach(m, machine);
  REQUIRE(machine.start().is_ok());
  m.trace.take();

  const sae::fsm::DispatchResult result = machine.dispatch(Event::of(X));
  CHECK(result.outcome == EventOutcome::transitioned);
  CHECK(result.posted_processed == 3);
  CHECK_FALSE(result.work_limit_reached);
  REQUIRE(m.post_outcomes.size() == 5);
  CHECK(m.post_outcomes[0] == EventOutcome::queued);
  CHECK(m.post_outcomes[2] == EventOutcome::queued);
  CHECK(m.post_outcomes[3] == EventOutcome::queue_full);
  CHECK(m.post_outcomes[4] == EventOutcome::queue_full);
  CHECK(machine.queue_overflow_count() == 2);
  CHECK(m.trace.overflows == 2);
  // The posted events are processed only after the whole exit/entry chain, in FIFO order.
  CHECK(m.trace.take() ==
        "d-X;d-EXIT;c-EXIT;b-EXIT;a-EXIT;p-ENTRY;q-ENTRY;w-ENTRY;v-ENTRY;"
        "v-P;w-Q;v-P;");
  CHECK(machine.pending_events() == 0);
}

TEST_CASE("dispatch from inside a handler queues instead of nesting") {
  struct Owner {
    Hsm* machine = nullptr;
    std::vector<EventOutcome> nested;
    std::string log;
    Reply on_only(const Event& e) {
      if (e.signal == X) {
        nested.push_back(machine->dispatch(Event::of(Y)).outcome);
        log += "X-done;";
        return Reply::handled();
      }
      if (e.signal == Y) {
        log += "Y;";
        return Reply::handled();
      }
      return Reply::unhandled();
    }
  };
  static constexpr StateSpec kOne[] = {
      {"only", kTop, kNoInitial, &sae::fsm::member_handler<&Owner::on_only>}};
  Owner owner;
  Hsm machine(kOne, 1, 0, &owner);
  owner.machine = &machine;
  REQUIRE(machine.start().is_ok());
  const auto result = machine.dispatch(Event::of(X));
  CHECK(result.outcome == EventOutcome::handled);
  CHECK(result.posted_processed == 1);
  REQUIRE(owner.nested.size() == 1);
  CHECK(owner.nested[0] == EventOutcome::queued);
  CHECK(owner.log == "X-done;Y;");  // Y ran after X completed
}

TEST_CASE("the per-dispatch work limit stops a posting loop and keeps the rest queued") {
  struct PingPong {
    Hsm* machine = nullptr;
    int handled = 0;
    Reply on_state(const Event& e) {
      if (e.signal != P) return Reply::unhandled();
      ++handled;
      machine->post(Event::of(P));  // every P posts the next one
      return Reply::handled();
    }
  };
  static constexpr StateSpec kOne[] = {
      {"loop", kTop, kNoInitial, &sae::fsm::member_handler<&PingPong::on_state>}};
  PingPong owner;
  HsmOptions options;
  options.max_events_per_dispatch = 10;
  Hsm machine(kOne, 1, 0, &owner, options);
  owner.machine = &machine;
  REQUIRE(machine.start().is_ok());
  const auto result = machine.dispatch(Event::of(P));
  CHECK(result.posted_processed == 10);
  CHECK(result.work_limit_reached);
  CHECK(owner.handled == 11);  // the dispatched P plus 10 posted ones
  CHECK(machine.pending_events() == 1);
  CHECK(machine.process_pending() == 10);
  CHECK(owner.handled == 21);
  CHECK(machine.pending_events() == 1);
}

TEST_CASE("protocol errors are counted, traced and leave the configuration unchanged") {
  Scripted m = deep_machine();
  m.rules = {{d, X, Reply::transition_to(200, "nowhere")},
             {v, sae::fsm::kSignalEntry, Reply::transition_to(r, "entry may not transition")},
             {d, Y, Reply::transition_to(v, "go")}};
  Hsm machine(m.states.data(), m.states.size(), d, &m);
  attach(m, machine);
  REQUIRE(machine.start().is_ok());
  m.trace.take();

  CHECK(machine.dispatch(Event::of(X)).outcome == EventOutcome::handler_error);
  CHECK(machine.current_state() == d);
  CHECK(m.trace.take().empty());
  // The transition inside v's entry action is ignored; the transition to v completes.
  CHECK(machine.dispatch(Event::of(Y)).outcome == EventOutcome::transitioned);
  CHECK(machine.current_state() == v);
  CHECK(machine.handler_error_count() == 2);
  CHECK(m.trace.handler_errors == 2);
  // Users may not inject reserved signals.
  CHECK(machine.dispatch(Event::of(sae::fsm::kSignalEntry)).outcome ==
        EventOutcome::reserved_signal);
  CHECK(machine.post(Event::of(sae::fsm::kSignalExit)) == EventOutcome::reserved_signal);
}

TEST_CASE("event payloads round-trip plain data") {
  struct Goal {
    double x_m;
    double y_m;
    std::int32_t keyframe;
  };
  const Event e = Event::with(P, Goal{1.5, -2.25, 17});
  const Goal g = e.payload_as<Goal>();
  CHECK(e.signal == P);
  CHECK(g.x_m == 1.5);
  CHECK(g.y_m == -2.25);
  CHECK(g.keyframe == 17);
}

TEST_CASE("deep history: resume returns to the exact leaf, the pattern the SAE machine uses") {
  // active{discovery{lighthouse, frontier}, return_home} with deep history, paused. Expected
  // traces written by hand from QP's deep-history rule (qhsm_tran_hist): a transition to history
  // enters, from the least common ancestor down, the innermost state active when the composite
  // was last exited, with no initial drill below a leaf; before any exit it is an ordinary
  // transition to the composite (its initial drill).
  struct Robot {
    enum : StateId { active, discovery, lighthouse, frontier, return_home, paused };
    enum : Signal { kPause, kResume, kFrontierDone, kLighthouseDue, kHome };
    Hsm* machine = nullptr;
    std::string entries_by_history;  // entries that saw entering_by_history()
    void note_entry(const char* name) {
      if (machine->entering_by_history()) entries_by_history += std::string(name) + ";";
    }
    Reply on_active(const Event& e) {
      if (e.signal == sae::fsm::kSignalEntry) note_entry("active");
      if (e.signal == kPause) return Reply::transition_to(paused, "operator pause");
      if (e.signal == kHome) return Reply::transition_to(return_home, "home");
      return e.signal < 0 ? Reply::handled() : Reply::unhandled();
    }
    Reply on_discovery(const Event& e) {
      if (e.signal == sae::fsm::kSignalEntry) note_entry("discovery");
      if (e.signal == kLighthouseDue) return Reply::transition_to(lighthouse, "lighthouse due");
      return e.signal < 0 ? Reply::handled() : Reply::unhandled();
    }
    Reply on_lighthouse(const Event& e) {
      if (e.signal == sae::fsm::kSignalEntry) note_entry("lighthouse");
      if (e.signal == kFrontierDone) return Reply::transition_to(frontier, "spin finished");
      return e.signal < 0 ? Reply::handled() : Reply::unhandled();
    }
    Reply on_leaf(const char* name, const Event& e) {
      if (e.signal == sae::fsm::kSignalEntry) note_entry(name);
      return e.signal < 0 ? Reply::handled() : Reply::unhandled();
    }
    Reply on_frontier(const Event& e) { return on_leaf("frontier", e); }
    Reply on_return_home(const Event& e) { return on_leaf("return_home", e); }
    Reply on_paused(const Event& e) {
      if (e.signal == sae::fsm::kSignalEntry) note_entry("paused");
      if (e.signal == kResume) return Reply::transition_to_history(active, "operator resume");
      return e.signal < 0 ? Reply::handled() : Reply::unhandled();
    }
  };
  static constexpr StateSpec kRobot[] = {
      {"active", kTop, Robot::discovery, &sae::fsm::member_handler<&Robot::on_active>, true},
      {"discovery", Robot::active, Robot::frontier,
       &sae::fsm::member_handler<&Robot::on_discovery>},
      {"lighthouse", Robot::discovery, kNoInitial,
       &sae::fsm::member_handler<&Robot::on_lighthouse>},
      {"frontier", Robot::discovery, kNoInitial, &sae::fsm::member_handler<&Robot::on_frontier>},
      {"return_home", Robot::active, kNoInitial, &sae::fsm::member_handler<&Robot::on_return_home>},
      {"paused", kTop, kNoInitial, &sae::fsm::member_handler<&Robot::on_paused>},
  };
  const char* const kNames[] = {"PAUSE", "RESUME", "FRONTIER_DONE", "LIGHTHOUSE_DUE", "HOME"};
  Robot robot;
  Hsm machine(kRobot, 6, Robot::active, &robot);
  robot.machine = &machine;
  TraceText trace;
  trace.machine = &machine;
  trace.signal_names = kNames;
  machine.set_trace_hook(&TraceText::hook, &trace);

  SECTION("history before any exit: the composite's initial drill") {
    // A machine that starts in paused has never left active.
    Robot fresh_robot;
    Hsm fresh(kRobot, 6, Robot::paused, &fresh_robot);
    fresh_robot.machine = &fresh;
    TraceText fresh_trace;
    fresh_trace.machine = &fresh;
    fresh_trace.signal_names = kNames;
    fresh.set_trace_hook(&TraceText::hook, &fresh_trace);
    REQUIRE(fresh.start().is_ok());
    CHECK(fresh.history_of(Robot::active) == kTop);
    fresh_trace.take();
    fresh.dispatch(Event::of(Robot::kResume));
    CHECK(fresh_trace.take() ==
          "paused-RESUME;paused-EXIT;active-ENTRY;active-INIT;discovery-ENTRY;discovery-INIT;"
          "frontier-ENTRY;");
    CHECK(fresh.current_state() == Robot::frontier);
    CHECK(fresh_robot.entries_by_history == "active;discovery;frontier;");
    CHECK_FALSE(fresh.entering_by_history());
  }

  SECTION("pause in a nested leaf, resume to that leaf without the initial drills") {
    REQUIRE(machine.start().is_ok());
    CHECK(trace.take() ==
          "top-INIT;active-ENTRY;active-INIT;discovery-ENTRY;discovery-INIT;frontier-ENTRY;");
    machine.dispatch(Event::of(Robot::kLighthouseDue));
    CHECK(trace.take() == "discovery-LIGHTHOUSE_DUE;frontier-EXIT;lighthouse-ENTRY;");
    machine.dispatch(Event::of(Robot::kPause));
    CHECK(trace.take() == "active-PAUSE;lighthouse-EXIT;discovery-EXIT;active-EXIT;paused-ENTRY;");
    CHECK(machine.history_of(Robot::active) == Robot::lighthouse);
    CHECK_FALSE(machine.is_in(Robot::active));
    CHECK(robot.entries_by_history.empty());
    machine.dispatch(Event::of(Robot::kResume));
    CHECK(trace.take() ==
          "paused-RESUME;paused-EXIT;active-ENTRY;discovery-ENTRY;lighthouse-ENTRY;");
    CHECK(machine.current_state() == Robot::lighthouse);  // not the initial frontier
    CHECK(robot.entries_by_history == "active;discovery;lighthouse;");
    CHECK_FALSE(machine.entering_by_history());
    CHECK(std::string(machine.last_transition().reason) == "operator resume");
    CHECK(machine.last_transition().to == Robot::lighthouse);

    // Ordinary transitions afterwards do not see the flag; a later pause records the new leaf.
    robot.entries_by_history.clear();
    machine.dispatch(Event::of(Robot::kHome));
    CHECK(machine.current_state() == Robot::return_home);
    machine.dispatch(Event::of(Robot::kPause));
    machine.dispatch(Event::of(Robot::kResume));
    CHECK(machine.current_state() == Robot::return_home);
    CHECK(robot.entries_by_history == "active;return_home;");
  }

  SECTION("a history transition to a state without deep history is a handler error") {
    struct Bad {
      Reply on_a(const Event& e) {
        if (e.signal == 0) return Reply::transition_to_history(1, "no history here");
        return Reply::unhandled();
      }
    };
    static constexpr StateSpec kBad[] = {
        {"a", kTop, kNoInitial, &sae::fsm::member_handler<&Bad::on_a>},
        {"b", kTop, kNoInitial, nullptr},
    };
    Bad bad;
    Hsm bad_machine(kBad, 2, 0, &bad);
    REQUIRE(bad_machine.start().is_ok());
    CHECK(bad_machine.dispatch(Event::of(0)).outcome == EventOutcome::handler_error);
    CHECK(bad_machine.current_state() == 0);
    CHECK(bad_machine.handler_error_count() == 1);
  }

  SECTION("start() refuses deep history on a state without substates") {
    static constexpr StateSpec kLeafHistory[] = {
        {"a", kTop, kNoInitial, nullptr, true},
    };
    int unused = 0;
    Hsm leaf_machine(kLeafHistory, 1, 0, &unused);
    const auto status = leaf_machine.start();
    REQUIRE_FALSE(status.is_ok());
    CHECK_THAT(status.message(), Catch::Contains("'a'") && Catch::Contains("deep history"));
  }
}

TEST_CASE("bytes_required covers the queue and the path scratch") {
  HsmOptions options;
  options.max_nesting_depth = 8;
  options.event_queue_capacity = 16;
  CHECK(Hsm::bytes_required(options) == 8 * sizeof(StateId) + 16 * sizeof(Event));
}

namespace {

struct RecordLog {
  std::vector<TraceRecord> records;
  static void hook(void* context, const TraceRecord& record) {
    static_cast<RecordLog*>(context)->records.push_back(record);
  }
};

bool same_record(const TraceRecord& a, const TraceRecord& b) {
  return a.kind == b.kind && a.state == b.state && a.signal == b.signal;
}

}  // namespace

TEST_CASE("random machines: every transition exits and enters exactly below its domain") {
  // The expected records come from the domain formulation of the rules rather than from the
  // implementation's case analysis: the domain D is the handling state's parent for a
  // self-transition, the target when it is an ancestor, the handling state when the target is a
  // descendant, else the least common ancestor. Exit every active state strictly below D
  // innermost first, enter the target's chain strictly below D outermost first, then drill.
  sae::Random random(424242);
  for (int machine_index = 0; machine_index < 60; ++machine_index) {
    const std::size_t count = 2 + static_cast<std::size_t>(random.below(Scripted::kMaxStates - 1));
    Scripted m;
    std::vector<StateId> parent(count, kTop);
    for (std::size_t i = 1; i < count; ++i)
      parent[i] = random.bernoulli(0.2) ? kTop : static_cast<StateId>(random.below(i));
    auto ancestors_or_self = [&](StateId s) {
      std::vector<StateId> chain;
      for (; s != kTop; s = parent[s]) chain.push_back(s);
      return chain;  // innermost first
    };
    auto is_strict_ancestor = [&](StateId anc, StateId s) {
      for (StateId x = parent[s]; x != kTop; x = parent[x])
        if (x == anc) return true;
      return false;
    };
    std::vector<StateId> initial(count, kNoInitial);
    for (std::size_t i = 0; i < count; ++i) {
      std::vector<StateId> descendants;
      for (std::size_t j = 0; j < count; ++j)
        if (is_strict_ancestor(static_cast<StateId>(i), static_cast<StateId>(j)))
          descendants.push_back(static_cast<StateId>(j));
      if (!descendants.empty() && random.bernoulli(0.6))
        initial[i] = descendants[random.below(descendants.size())];
    }
    for (std::size_t i = 0; i < count; ++i)
      m.states.push_back(
          StateSpec{"n", parent[i], initial[i], handler_for(static_cast<StateId>(i))});
    const Signal kSignals = 5;
    for (std::size_t i = 0; i < count; ++i) {
      for (Signal sig = 0; sig < kSignals; ++sig) {
        const double u = random.uniform();
        if (u < 0.3)
          m.rules.push_back({static_cast<StateId>(i), sig,
                             Reply::transition_to(static_cast<StateId>(random.below(count)))});
        else if (u < 0.4)
          m.rules.push_back({static_cast<StateId>(i), sig, Reply::handled()});
      }
    }
    auto rule_for = [&](StateId s, Signal sig) -> const Rule* {
      for (const Rule& rule : m.rules)
        if (rule.state == s && rule.signal == sig) return &rule;
      return nullptr;
    };
    std::vector<TraceRecord> expected;
    auto expect = [&](TraceKind kind, StateId state, Signal signal) {
      TraceRecord record;
      record.kind = kind;
      record.state = state;
      record.signal = signal;
      expected.push_back(record);
    };
    // Enters the chain strictly below `domain` down to `target`, then drills; returns the leaf.
    auto expect_entries = [&](StateId domain, StateId target) {
      std::vector<StateId> chain;
      for (StateId x = target; x != domain; x = parent[x]) chain.push_back(x);
      for (std::size_t k = chain.size(); k > 0; --k)
        expect(TraceKind::entry, chain[k - 1], sae::fsm::kSignalEntry);
      StateId leaf = target;
      while (initial[leaf] != kNoInitial) {
        expect(TraceKind::init, leaf, sae::fsm::kSignalInit);
        const StateId next = initial[leaf];
        chain.clear();
        for (StateId x = next; x != leaf; x = parent[x]) chain.push_back(x);
        for (std::size_t k = chain.size(); k > 0; --k)
          expect(TraceKind::entry, chain[k - 1], sae::fsm::kSignalEntry);
        leaf = next;
      }
      return leaf;
    };

    HsmOptions options;
    options.max_nesting_depth = Scripted::kMaxStates;
    const StateId start_state = static_cast<StateId>(random.below(count));
    Hsm machine(m.states.data(), m.states.size(), start_state, &m, options);
    RecordLog log;
    machine.set_trace_hook(&RecordLog::hook, &log);
    REQUIRE(machine.start().is_ok());
    expect(TraceKind::init, kTop, sae::fsm::kSignalInit);
    StateId leaf = expect_entries(kTop, start_state);
    INFO("machine " << machine_index << " with " << count << " states");
    REQUIRE(log.records.size() == expected.size());
    for (std::size_t k = 0; k < expected.size(); ++k)
      CHECK(same_record(log.records[k], expected[k]));
    REQUIRE(machine.current_state() == leaf);

    for (int step = 0; step < 40; ++step) {
      const Signal sig = static_cast<Signal>(random.below(kSignals));
      expected.clear();
      log.records.clear();
      StateId source = kTop;
      const Rule* rule = nullptr;
      for (StateId x = leaf; x != kTop && rule == nullptr; x = parent[x]) {
        rule = rule_for(x, sig);
        if (rule != nullptr) source = x;
      }
      EventOutcome expected_outcome = EventOutcome::ignored;
      if (rule == nullptr) {
        expect(TraceKind::ignored, kTop, sig);
      } else if (rule->reply.kind == Reply::Kind::handled) {
        expect(TraceKind::handled, source, sig);
        expected_outcome = EventOutcome::handled;
      } else {
        expected_outcome = EventOutcome::transitioned;
        const StateId target = rule->reply.target;
        expect(TraceKind::transition, source, sig);
        StateId domain;
        if (target == source) {
          domain = parent[source];
        } else if (is_strict_ancestor(target, source)) {
          domain = target;
        } else if (is_strict_ancestor(source, target)) {
          domain = source;
        } else {
          domain = kTop;
          const std::vector<StateId> up = ancestors_or_self(source);
          for (StateId x = parent[target]; x != kTop && domain == kTop; x = parent[x])
            for (StateId y : up)
              if (y == x) domain = x;
        }
        for (StateId x = leaf; x != domain; x = parent[x])
          expect(TraceKind::exit, x, sae::fsm::kSignalExit);
        leaf = expect_entries(domain, target);
      }
      INFO("step " << step << " signal " << sig);
      CHECK(machine.dispatch(Event::of(sig)).outcome == expected_outcome);
      REQUIRE(log.records.size() == expected.size());
      for (std::size_t k = 0; k < expected.size(); ++k)
        CHECK(same_record(log.records[k], expected[k]));
      REQUIRE(machine.current_state() == leaf);
      for (StateId x : ancestors_or_self(leaf)) CHECK(machine.is_in(x));
    }
  }
}
