#pragma once
// The reasoning steps of a diagnose round that refine the best-scoring candidate before it is added: simplest
// sufficient first, then the widest set of actions it holds on (the channel from the signature follows, in
// diagnose.cpp).
#include <array>
#include <optional>
#include <vector>

#include "calib/diagnose.h"

namespace ans::calib {

// The same change without what it depends on: one constant block.
motion::Effect without_dependence(const motion::Effect& e);

// A mean change by level whose levels mostly share one value (two causes, one of them everywhere) gives way to a
// constant change when that order scores better by BIC two rungs ahead: the same change without the dependence
// (in any channel, an offset also as a scale) or the grammar's best constant change on some of the same actions
// (`cands`: this round's scored candidates; what a per-action level change holds may be one component on the
// turns only). nullopt: keep `pick`.
std::optional<Candidate> simpler_first(const motion::MotionModel& model, const Candidate& pick,
                                       const std::vector<Candidate>& cands, const StepSet& train,
                                       const StepSet& heldout, const std::vector<double>& base_train,
                                       const std::vector<double>& base_held, const DiagnoseOptions& opt);

// A dependence must hold on the held-out episodes. A covariate that is constant within an episode (a floor, a
// payload, a decoy zone) has as many independent values as there are episodes, not steps: by level it can fit the
// train episodes' own differences (real robots differ from run to run), which the train BIC, counted over steps,
// rewards. The same change without the dependence replaces `pick` when it is significant and the dependence gains
// no more on the held-out steps than its extra parameters (the bar of significance, per parameter).
// nullopt: keep `pick`.
std::optional<Candidate> flat_unless_dependence_holds(const motion::MotionModel& model, const Candidate& pick,
                                                      const StepSet& train, const StepSet& heldout,
                                                      const std::vector<double>& base_train,
                                                      const std::vector<double>& base_held,
                                                      const DiagnoseOptions& opt);

// The same change on more actions (a floor slips under the turns too). The added actions may carry a second,
// constant change of their own (a wrong track width on every turn, seen only by the odometry): fitted alone, the
// wider change must then also soak that up and loses to the narrow one. So each width is also compared with a
// constant change of the added actions beside it, in the channel that suits it best.
// The widest version of `pick` (a term on fewer than all actions, not by action x previous action) that beats it
// by more than `margin_bic`, alone or each beside the best constant change of the added actions; fitted alone on
// `model` and scored. nullopt: keep `pick`.
std::optional<Candidate> widen(const motion::MotionModel& model, const Candidate& pick, const StepSet& train,
                               const StepSet& heldout, const std::vector<double>& base_train,
                               const std::vector<double>& base_held, const DiagnoseOptions& opt,
                               double margin_bic = 10.0);

// The train gain of the change in each channel (ev.fits) with the ladder's earlier effects (model.effects from
// `first` on) refitted beside it. An effect added before this change was known has soaked up part of it (a seen
// scale shared by forward and the turns, pulled by the turns' odometry error); the gains without that refit
// favour the channel that undoes the distortion. -inf for a channel the change has no version in (a mode).
std::array<double, 3> channel_gains_refitted(const motion::MotionModel& model, size_t first, const ChannelEvidence& ev,
                                             const StepSet& train, int sweeps = 2);

}  // namespace ans::calib
