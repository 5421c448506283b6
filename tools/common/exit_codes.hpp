#pragma once
// The exit status of every sae tool (sae-sim, sae-eval, sae-run, sae-replay, sae-pgo), one
// convention written once; tools/README.md and the README's tables list what each tool means by
// each. A mission that fails (success false in summary.json) is a result, not a tool failure: the
// run ended and its outputs are written, so it exits kExitOk.
namespace sae::tools {

// Done: the run ended and every output is written; the replay matched; every episode ran.
constexpr int kExitOk = 0;
// Done, and the answer is no: the replay diverged; some sae-eval episodes are errors (crashed,
// hung, a world that did not load); sae-run --probe found a device missing or wrong.
constexpr int kExitFailed = 1;
// Refused before any work: bad arguments, or an input (file, setting, folder) that is missing, of
// the wrong kind or format, cut off, inconsistent or absurd. The message names the file and the
// line, byte offset or key.
constexpr int kExitBadInput = 2;
// Could not do the work or keep it: an output that cannot be written, a device that fails to open
// or start, a recording that fails. Outputs written before the failure stay.
constexpr int kExitRunError = 3;
// Stopped by SIGINT or SIGTERM where that ends the tool before its work is done (sae-eval: the
// finished episodes are recorded): 128 + the signal number, as a shell reports it.
constexpr int kExitInterruptedBase = 128;

}  // namespace sae::tools
