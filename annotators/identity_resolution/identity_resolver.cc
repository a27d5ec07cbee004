#include "identity_resolver.h"

#include <algorithm>
#include <cmath>

#include "assignment.h"

namespace percas::annotators::identity {

namespace {

// Half the L1 distance of two normalised histograms: 0 equal, 1 disjoint.
double HistogramDistance(const std::vector<float>& a, const std::vector<float>& b) {
  double sa = 0, sb = 0;
  for (float x : a) sa += x;
  for (float x : b) sb += x;
  if (sa <= 0 || sb <= 0) return 1;
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d += std::abs(a[i] / sa - b[i] / sb);
  return std::min(1.0, d / 2);
}

// An object left its place when it is gone or its place is seen empty now.
bool LeftItsPlace(const ObjectBelief& b, PlaceView place) {
  return b.state == ObjectState::kGone || place == PlaceView::kEmpty;
}

// What explaining `o` by `b` away from b's place costs: appearance, the
// full position share, and a little more for a longer move.
double MovedCost(const Observation& o, const ObjectBelief& b, double appearance, const ResolverParams& params) {
  return (1 - params.position_weight) * appearance + params.position_weight +
         params.move_weight * std::min(1.0, (o.position - b.position).norm() / params.move_scale);
}

// Occlusion by nearer things and the image border only ever shorten a
// view, so a view clearly taller than an object whose top was seen is
// another object, however alike the rest. (Shorter views say nothing: the
// generator's and real tables' occlusions cut objects by a fifth and more.)
// Twice: one view may be a low piece of an over-segmented object.
bool TallerThan(const Observation& o, const ObjectBelief& b, const ResolverParams& params) {
  constexpr std::int64_t kTopsForAHeight = 2;
  return params.height_gate > 0 && b.tops_seen >= kTopsForAHeight && b.extent[2] > 0 &&
         o.extent[2] > (1 + params.height_gate) * b.extent[2];
}

}  // namespace

double AppearanceDistance(const Observation& o, const ObjectBelief& b, const ResolverParams& params) {
  double sum = 0, weights = 0;
  if (!o.color_histogram.empty() && o.color_histogram.size() == b.color_histogram.size()) {
    sum += params.color_weight * HistogramDistance(o.color_histogram, b.color_histogram);
    weights += params.color_weight;
  }
  if (o.extent.minCoeff() > 0 && b.extent.minCoeff() > 0) {
    double relative = 0;
    for (int k = 0; k < 3; ++k) {
      // The rest is beyond the border or hidden.
      if ((k < 2 ? o.cut() : o.top_cut) && o.extent[k] < b.extent[k]) continue;
      relative += std::abs(o.extent[k] - b.extent[k]) / std::max(o.extent[k], b.extent[k]);
    }
    sum += params.size_weight * std::min(1.0, relative / 3 / params.size_scale);
    weights += params.size_weight;
  }
  // Shape classes from partial views disagree now and then: the distance is
  // the share of the belief's votes for other classes.
  float votes = 0, agreeing = 0;
  for (std::size_t i = 0; i < b.shape_names.size() && i < b.shape_votes.size(); ++i) {
    votes += b.shape_votes[i];
    if (o.shape && b.shape_names[i] == *o.shape) agreeing += b.shape_votes[i];
  }
  if (o.shape && votes > 0) {
    sum += params.shape_weight * (1.0 - agreeing / votes);
    weights += params.shape_weight;
  }
  return weights > 0 ? sum / weights : 1.0;
}

Observation ViewOf(const ObjectBelief& b) {
  Observation o;
  o.frame = b.frame;
  o.position = b.position;
  o.extent = b.extent;
  o.color_histogram = b.color_histogram;
  o.colors = b.colors;
  const auto best = std::max_element(b.shape_votes.begin(), b.shape_votes.end());
  if (best != b.shape_votes.end()) o.shape = b.shape_names[static_cast<std::size_t>(best - b.shape_votes.begin())];
  return o;
}

std::vector<int> Successors(const std::vector<ObjectBelief>& beliefs, const ResolverParams& params) {
  std::vector<int> out(beliefs.size(), -1);
  std::vector<double> closest(beliefs.size(), params.moved_appearance_gate);
  for (std::size_t k = 0; k < beliefs.size(); ++k) {
    const ObjectBelief& later = beliefs[k];
    if (later.sightings < params.fold_min_sightings) continue;
    const Observation view = ViewOf(later);
    for (std::size_t j = 0; j < beliefs.size(); ++j) {
      const ObjectBelief& b = beliefs[j];
      if (j == k || b.frame != later.frame || later.first_seen_ns <= b.last_seen_ns) continue;
      const double d = AppearanceDistance(view, b, params);
      if (d <= closest[j]) closest[j] = d, out[j] = static_cast<int>(k);
    }
  }
  return out;
}

bool WithinPlaceGate(const Observation& o, const ObjectBelief& b, const ResolverParams& params) {
  return o.frame == b.frame && (o.position - b.position).norm() <= params.position_gate + o.position_uncertainty;
}

bool IsAnotherObject(const Observation& o, const ObjectBelief& b, const BeliefContext& context,
                     const ResolverParams& params, double appearance) {
  if (o.frame != b.frame || appearance > params.appearance_gate || TallerThan(o, b, params)) return true;
  // Its look-alike that appeared once it was out of sight may be it,
  // moved: then a view that is not even a look-alike of it is likelier
  // something new put in its place.
  return context.succeeded && appearance > params.look_alike_gate;
}

bool Overlaps(const Observation& o, const ObjectBelief& b) {
  if (o.frame != b.frame || o.extent[1] <= 0 || b.extent[1] <= 0) return false;
  return (o.position - b.position).norm() + o.position_uncertainty < 0.5 * (o.extent[1] + b.extent[1]);
}

double MatchCost(const Observation& o, const ObjectBelief& b, const BeliefContext& context, const ResolverParams& params) {
  return MatchCost(o, b, context, params, AppearanceDistance(o, b, params));
}

double MatchCost(const Observation& o, const ObjectBelief& b, const BeliefContext& context, const ResolverParams& params,
                 double appearance) {
  // (Away from its place only a view within moved_appearance_gate may be
  // it, so the look-alike rule of IsAnotherObject matters in its place.)
  if (IsAnotherObject(o, b, context, params, appearance)) return kForbidden;
  const double distance = (o.position - b.position).norm();
  const double gate = params.position_gate + o.position_uncertainty;
  const double appearance_share = 1 - params.position_weight;
  if (distance <= gate) {
    // A gone object showing up in its old place again is less likely than
    // a look-alike moved there while its own place was seen empty.
    return appearance_share * appearance + params.position_weight * distance / gate +
           (b.state == ObjectState::kGone ? params.return_penalty : 0.0);
  }
  // Away from its place: the same object if it looks the same and either
  // its place was seen empty this very frame, or it left earlier (gone) and
  // is distinctive. Look-alikes away from their places are told apart by
  // nothing, so they are not merged. A short move beats a long one.
  if (appearance > params.moved_appearance_gate) return kForbidden;
  const bool seen_empty = context.place == PlaceView::kEmpty;
  // Pushed aside: its place is in view and occupied, and this view's box
  // overlaps the remembered one. What occupies the place is then the
  // object itself, a little further on; that it is still in view makes it
  // likelier than a look-alike that left earlier. (Were it seen in its
  // place, that view would take it, cheaper.)
  const double reach = 0.5 * (o.extent.head<2>().maxCoeff() + b.extent.head<2>().maxCoeff());
  if (context.place == PlaceView::kOccupied && distance <= reach) {
    return appearance_share * appearance + params.position_weight * distance / reach;
  }
  // Nobody saw it leave (its place out of view or hidden): a new object
  // that merely resembles it is as likely, so only a closer look will do.
  if (!LeftItsPlace(b, context.place) &&
      (params.unseen_move_appearance_gate <= 0 || appearance > params.unseen_move_appearance_gate)) {
    return kForbidden;
  }
  if (!seen_empty && !(context.distinctive && context.place != PlaceView::kOccupied)) return kForbidden;
  return MovedCost(o, b, appearance, params);
}

double MatchProbability(double cost, const ResolverParams& params) {
  const double boundary = params.new_object_cost + params.not_seen_cost;
  return 1 / (1 + std::exp((cost - boundary) / (0.1 * boundary)));
}

bool IsFragmentOf(const Observation& piece, const Observation& whole, const ObjectBelief& b) {
  if (piece.frame != b.frame || b.extent.minCoeff() <= 0) return false;
  const double reach = 0.5 * b.extent.norm() + 0.02;
  if ((piece.position - whole.position).norm() > reach && (piece.position - b.position).norm() > reach) return false;
  // Beside a view whose top is cut, the object may rise into the piece:
  // its height is no bound then.
  const double piece_side = whole.top_cut ? piece.extent.head<2>().maxCoeff() : piece.extent.maxCoeff();
  if (piece_side > b.extent.maxCoeff() + 0.02) return false;
  if (!piece.color_histogram.empty() && piece.color_histogram.size() == b.color_histogram.size() &&
      HistogramDistance(piece.color_histogram, b.color_histogram) > 0.35) {
    return false;
  }
  return true;
}

Eigen::MatrixXd AppearanceMatrix(const std::vector<Observation>& observations, const std::vector<ObjectBelief>& beliefs,
                                 const ResolverParams& params) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(observations.size()), static_cast<Eigen::Index>(beliefs.size()));
  for (std::size_t i = 0; i < observations.size(); ++i) {
    for (std::size_t j = 0; j < beliefs.size(); ++j) {
      out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = AppearanceDistance(observations[i], beliefs[j], params);
    }
  }
  return out;
}

std::vector<std::vector<bool>> Distinctive(const std::vector<Observation>& observations,
                                           const std::vector<ObjectBelief>& beliefs, const std::vector<PlaceView>& places,
                                           const ResolverParams& params, const Eigen::MatrixXd& appearance_matrix) {
  const std::size_t h = observations.size(), t = beliefs.size();
  std::vector<std::vector<double>> appearance(h, std::vector<double>(t, 1.0));
  std::vector<std::vector<bool>> at_place(h, std::vector<bool>(t, false));  // within the place gate
  // in_place[j]: the observations seen at belief j's place looking like it.
  // (Only where the observation is in the place of that one belief alone:
  // one between two look-alikes' places shows neither.)
  std::vector<std::vector<std::size_t>> in_place(t);
  std::vector<bool> observation_in_place(h, false);
  for (std::size_t i = 0; i < h; ++i) {
    std::vector<std::size_t> places_of_i;
    for (std::size_t j = 0; j < t; ++j) {
      if (observations[i].frame != beliefs[j].frame) continue;
      appearance[i][j] = appearance_matrix(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      at_place[i][j] = WithinPlaceGate(observations[i], beliefs[j], params);
      if (appearance[i][j] <= params.moved_appearance_gate && at_place[i][j]) places_of_i.push_back(j);
    }
    observation_in_place[i] = !places_of_i.empty();
    if (places_of_i.size() == 1) in_place[places_of_i[0]].push_back(i);
  }
  const auto left = [&](std::size_t j) {
    return LeftItsPlace(beliefs[j], j < places.size() ? places[j] : PlaceView::kUnknown);
  };
  const auto seen_in_place_by_other = [&](std::size_t j, std::size_t i) {
    return std::any_of(in_place[j].begin(), in_place[j].end(), [&](std::size_t k) { return k != i; });
  };
  std::vector<std::vector<bool>> out(h, std::vector<bool>(t, false));
  for (std::size_t i = 0; i < h; ++i) {
    for (std::size_t j = 0; j < t; ++j) {
      if (appearance[i][j] > params.moved_appearance_gate) continue;
      // The remembered objects it may be instead, leaving out those another
      // observation shows in their places.
      // One in whose place this observation stands counts even so: the
      // observation may be that one (or a piece of it), where it stands.
      bool competitor = false, competitor_left = false, in_competitor_place = false;
      for (std::size_t k = 0; k < t; ++k) {
        if (k == j || appearance[i][k] > params.look_alike_gate) continue;
        in_competitor_place = in_competitor_place || at_place[i][k];
        if (seen_in_place_by_other(k, i)) continue;
        competitor = true;
        competitor_left = competitor_left || left(k);
      }
      // Another observation, not in a place of its own, that looks like it.
      bool rival = false;
      for (std::size_t k = 0; k < h && !rival; ++k) {
        rival = k != i && !observation_in_place[k] && appearance[k][j] <= params.moved_appearance_gate;
      }
      // Without competitors it is the one; among look-alikes, the only one
      // seen to leave its place is the one that moved.
      out[i][j] = !rival && !in_competitor_place && (!competitor || (left(j) && !competitor_left));
    }
  }
  return out;
}

namespace {

// Calls visit(k, m) for each observation k that shows remembered object m
// in its place (within its place gate, looking like it): the objects whose
// pieces PiecesBesideTheirObjects and NearestObjectBeside look for.
template <class Visit>
void ForEachObjectSeenInItsPlace(const std::vector<Observation>& observations, const std::vector<ObjectBelief>& beliefs,
                                 const ResolverParams& params, const Eigen::MatrixXd& appearance, Visit visit) {
  for (std::size_t k = 0; k < observations.size(); ++k) {
    for (std::size_t m = 0; m < beliefs.size(); ++m) {
      if (appearance(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(m)) <= params.appearance_gate &&
          WithinPlaceGate(observations[k], beliefs[m], params)) {
        visit(k, m);
      }
    }
  }
}

}  // namespace

std::vector<int> PiecesBesideTheirObjects(const std::vector<Observation>& observations,
                                          const std::vector<ObjectBelief>& beliefs, const ResolverParams& params,
                                          const Eigen::MatrixXd& appearance) {
  std::vector<int> out(observations.size(), -1);
  ForEachObjectSeenInItsPlace(observations, beliefs, params, appearance, [&](std::size_t k, std::size_t m) {
    const Observation& whole = observations[k];
    const ObjectBelief& b = beliefs[m];
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const Observation& piece = observations[i];
      if (i == k || out[i] >= 0 || piece.extent.prod() >= 0.5 * b.extent.prod() || !IsFragmentOf(piece, whole, b)) {
        continue;
      }
      out[i] = static_cast<int>(m);
    }
  });
  return out;
}

std::vector<int> NearestObjectBeside(const std::vector<Observation>& observations,
                                     const std::vector<ObjectBelief>& beliefs, const ResolverParams& params,
                                     const Eigen::MatrixXd& appearance) {
  std::vector<int> out(observations.size(), -1);
  std::vector<double> nearest(observations.size(), kForbidden);
  ForEachObjectSeenInItsPlace(observations, beliefs, params, appearance, [&](std::size_t k, std::size_t m) {
    const Observation& whole = observations[k];
    const ObjectBelief& b = beliefs[m];
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const Observation& piece = observations[i];
      if (i == k || piece.points == 0 || 2 * piece.points >= whole.points || !IsFragmentOf(piece, whole, b)) continue;
      const double d = (piece.position - b.position).norm();
      if (d < nearest[i]) nearest[i] = d, out[i] = static_cast<int>(m);
    }
  });
  return out;
}

Resolution Resolve(const std::vector<Observation>& observations, const std::vector<ObjectBelief>& beliefs,
                   const std::vector<PlaceView>& places, const ResolverParams& params,
                   const Eigen::MatrixXd* appearance_matrix) {
  const int h = static_cast<int>(observations.size());
  const int t = static_cast<int>(beliefs.size());
  Resolution out;
  out.belief_of.assign(static_cast<std::size_t>(h), -1);
  out.probability.assign(static_cast<std::size_t>(h), 1.0);
  out.candidates.assign(static_cast<std::size_t>(h), {});
  out.displaced.assign(static_cast<std::size_t>(t), false);
  if (h == 0) return out;
  const Eigen::MatrixXd own_appearance =
      appearance_matrix ? Eigen::MatrixXd() : AppearanceMatrix(observations, beliefs, params);
  const Eigen::MatrixXd& appearance = appearance_matrix ? *appearance_matrix : own_appearance;
  const std::vector<std::vector<bool>> distinctive = Distinctive(observations, beliefs, places, params, appearance);
  const std::vector<int> piece_of = PiecesBesideTheirObjects(observations, beliefs, params, appearance);
  const std::vector<int> beside = NearestObjectBeside(observations, beliefs, params, appearance);
  std::vector<BeliefContext> contexts(static_cast<std::size_t>(t));
  const std::vector<int> successor = Successors(beliefs, params);
  for (int j = 0; j < t; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    if (uj < places.size()) contexts[uj].place = places[uj];
    contexts[uj].succeeded = successor[uj] >= 0;
  }
  // Rows: observations, then one per belief (its "not seen" slot).
  // Columns: beliefs, then one per observation (its "new object" slot).
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(h + t, t + h, kForbidden);
  Eigen::MatrixXd match(h, t);
  for (int i = 0; i < h; ++i) {
    for (int j = 0; j < t; ++j) {
      BeliefContext context = contexts[static_cast<std::size_t>(j)];
      context.distinctive = distinctive[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const Observation& o = observations[static_cast<std::size_t>(i)];
      const ObjectBelief& b = beliefs[static_cast<std::size_t>(j)];
      // A piece of an object seen in its place does not travel elsewhere.
      const bool away = !WithinPlaceGate(o, b, params);
      // Nor does a view beside an object seen in its place, that may be a
      // piece of it, stand for a farther one (a look-alike whose place
      // gate it reaches).
      const int near = beside[static_cast<std::size_t>(i)];
      const bool farther_than_its_object =
          near >= 0 && near != j &&
          (o.position - b.position).norm() > (o.position - beliefs[static_cast<std::size_t>(near)].position).norm();
      match(i, j) = (piece_of[static_cast<std::size_t>(i)] >= 0 && piece_of[static_cast<std::size_t>(i)] != j && away) ||
                            farther_than_its_object
                        ? kForbidden
                        : MatchCost(o, b, context, params, appearance(i, j));
      cost(i, j) = match(i, j);
    }
    cost(i, t + i) = params.new_object_cost;
  }
  for (int j = 0; j < t; ++j) {
    cost(h + j, j) = params.not_seen_cost;
    for (int k = 0; k < h; ++k) cost(h + j, t + k) = 0;
  }
  const std::vector<int> column = SolveAssignment(cost);
  std::vector<bool> taken(static_cast<std::size_t>(t), false);
  for (int i = 0; i < h; ++i) {
    if (column[static_cast<std::size_t>(i)] < t) taken[static_cast<std::size_t>(column[static_cast<std::size_t>(i)])] = true;
  }
  // A remembered object not seen, where another object now stands.
  for (int j = 0; j < t; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    if (taken[uj] || contexts[uj].place != PlaceView::kOccupied) continue;
    for (int i = 0; i < h && !out.displaced[uj]; ++i) {
      const Observation& o = observations[static_cast<std::size_t>(i)];
      out.displaced[uj] = Overlaps(o, beliefs[uj]) && IsAnotherObject(o, beliefs[uj], contexts[uj], params, appearance(i, j));
    }
  }
  const double boundary = params.new_object_cost + params.not_seen_cost;
  const double temperature = 0.1 * boundary;
  for (int i = 0; i < h; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const int j = column[ui];
    if (j < t) {
      out.belief_of[ui] = j;
      out.probability[ui] = MatchProbability(match(i, j), params);
      // In the place of an object whose look-alike turned up since it was
      // last seen: either it never moved and the look-alike is another, or
      // it moved there unseen and this is something new put in its place.
      // The frames cannot tell (each story has one unseen event); which of
      // the two views fits it closer says how likely each is.
      const int later = successor[static_cast<std::size_t>(j)];
      const ObjectBelief& b = beliefs[static_cast<std::size_t>(j)];
      if (later >= 0 && WithinPlaceGate(observations[ui], b, params)) {
        const double share = 1 - params.position_weight;
        const double moved = share * AppearanceDistance(ViewOf(beliefs[static_cast<std::size_t>(later)]), b, params);
        const double stayed = share * appearance(i, j);
        out.probability[ui] = std::min(out.probability[ui], 1 / (1 + std::exp((stayed - moved) / temperature)));
        out.candidates[ui] = {{j, out.probability[ui]}};
        continue;
      }
    } else {
      double best = kForbidden;
      for (int k = 0; k < t; ++k) best = std::min(best, match(i, k));
      out.probability[ui] = std::isfinite(best) ? 1 - MatchProbability(best, params) : 1.0;
    }
    // The alternatives a reader of the result should know of: every belief
    // not taken by another observation that looks the same, as a moved
    // look-alike would pay, weighed against "new" by the same logistic.
    const Observation& o = observations[ui];
    std::vector<std::pair<int, double>> alternatives;  // belief, cost
    for (int k = 0; k < t; ++k) {
      if (taken[static_cast<std::size_t>(k)] && k != j) continue;
      double c = match(i, k);
      if (!std::isfinite(c)) {
        const ObjectBelief& b = beliefs[static_cast<std::size_t>(k)];
        if (o.frame != b.frame || contexts[static_cast<std::size_t>(k)].place == PlaceView::kEmpty) continue;
        const double a = appearance(i, k);
        if (a > params.moved_appearance_gate) continue;
        c = MovedCost(o, b, a, params);
      }
      alternatives.emplace_back(k, c);
    }
    if (alternatives.empty() || (alternatives.size() == 1 && alternatives[0].first == j)) continue;
    // Relative weights exp(-cost / temperature), "new" at the boundary cost.
    double total = std::exp(-boundary / temperature);
    for (const auto& [k, c] : alternatives) total += std::exp(-c / temperature);
    for (const auto& [k, c] : alternatives) out.candidates[ui].push_back({k, std::exp(-c / temperature) / total});
    std::sort(out.candidates[ui].begin(), out.candidates[ui].end(),
              [](const Candidate& a, const Candidate& b) { return a.probability > b.probability; });
  }
  return out;
}

void Fold(ObjectBelief& belief, const ObjectBelief& later) {
  const double total = static_cast<double>(belief.sightings + later.sightings);
  const double w = total > 0 ? static_cast<double>(later.sightings) / total : 0.5;
  if (belief.extent.minCoeff() > 0 && later.extent.minCoeff() > 0) {
    const double height = std::max(belief.extent.z(), later.extent.z());  // the tallest view's, as in Observe
    belief.extent = (1 - w) * belief.extent + w * later.extent;
    belief.extent.z() = height;
  } else if (later.extent.minCoeff() > 0) {
    belief.extent = later.extent;
  }
  if (belief.color_histogram.size() == later.color_histogram.size()) {
    for (std::size_t i = 0; i < later.color_histogram.size(); ++i) {
      belief.color_histogram[i] = static_cast<float>((1 - w) * belief.color_histogram[i] + w * later.color_histogram[i]);
    }
  } else if (!later.color_histogram.empty()) {
    belief.color_histogram = later.color_histogram;
  }
  if (!later.colors.empty()) belief.colors = later.colors;
  for (std::size_t i = 0; i < later.shape_names.size() && i < later.shape_votes.size(); ++i) {
    const auto at = std::find(belief.shape_names.begin(), belief.shape_names.end(), later.shape_names[i]);
    if (at == belief.shape_names.end()) {
      belief.shape_names.push_back(later.shape_names[i]);
      belief.shape_votes.push_back(later.shape_votes[i]);
    } else {
      belief.shape_votes[static_cast<std::size_t>(at - belief.shape_names.begin())] += later.shape_votes[i];
    }
  }
  belief.sightings += later.sightings;
  belief.tops_seen += later.tops_seen;
  belief.first_seen_ns = std::min(belief.first_seen_ns, later.first_seen_ns);
  if (later.last_seen_ns >= belief.last_seen_ns) {
    belief.position = later.position;
    belief.orientation = later.orientation;
    belief.state = later.state;
    belief.last_seen_ns = later.last_seen_ns;
    belief.last_frame_index = later.last_frame_index;
    belief.last_frame_id = later.last_frame_id;
    belief.recent_frames.insert(belief.recent_frames.end(), later.recent_frames.begin(), later.recent_frames.end());
  } else {
    belief.recent_frames.insert(belief.recent_frames.begin(), later.recent_frames.begin(), later.recent_frames.end());
  }
  if (belief.recent_frames.size() > 20) {
    belief.recent_frames.erase(belief.recent_frames.begin(),
                               belief.recent_frames.end() - 20);
  }
}

void Observe(ObjectBelief& belief, const Observation& o, std::int64_t stamp_ns, std::int64_t frame_index,
             const std::string& frame_id) {
  const double n = static_cast<double>(belief.sightings);
  // Running means, capped so that a long-lived object still adapts.
  const double keep = std::min(n, 9.0) / (std::min(n, 9.0) + 1);
  if (belief.sightings == 0 || belief.extent.minCoeff() <= 0) {
    belief.extent = o.extent;
  } else if (o.cut()) {
    belief.extent = belief.extent.cwiseMax(o.extent);  // a cut view only tells the object is at least this big
  } else {
    // Views are only ever cut shorter (and pieces of an over-segmented
    // object are lower): the tallest view is the height. An average would
    // sink with every sliver, and the height gate refuse the object whole.
    const double height = std::max(belief.extent.z(), o.extent.z());
    belief.extent = keep * belief.extent + (1 - keep) * o.extent;
    belief.extent.z() = height;
  }
  if (!o.top_cut) ++belief.tops_seen;
  if (!o.color_histogram.empty()) {
    if (belief.color_histogram.size() != o.color_histogram.size()) {
      belief.color_histogram = o.color_histogram;
    } else {
      for (std::size_t i = 0; i < o.color_histogram.size(); ++i) {
        belief.color_histogram[i] = static_cast<float>(keep * belief.color_histogram[i] + (1 - keep) * o.color_histogram[i]);
      }
    }
  }
  if (!o.colors.empty()) belief.colors = o.colors;
  if (o.shape) {
    const auto at = std::find(belief.shape_names.begin(), belief.shape_names.end(), *o.shape);
    if (at == belief.shape_names.end()) {
      belief.shape_names.push_back(*o.shape);
      belief.shape_votes.push_back(std::max(o.shape_confidence, 0.01f));
    } else {
      belief.shape_votes[static_cast<std::size_t>(at - belief.shape_names.begin())] += std::max(o.shape_confidence, 0.01f);
    }
  }
  belief.position = o.position;
  belief.orientation = o.orientation;
  belief.state = ObjectState::kPresent;
  if (belief.sightings == 0) belief.first_seen_ns = stamp_ns;
  ++belief.sightings;
  belief.last_seen_ns = stamp_ns;
  belief.last_frame_index = frame_index;
  belief.last_frame_id = frame_id;
  belief.recent_frames.push_back(frame_id);
  if (belief.recent_frames.size() > 20) belief.recent_frames.erase(belief.recent_frames.begin());
}

PlaceView CheckPlace(const PointCloud& cloud, const CameraIntrinsics& camera, const Eigen::Isometry3d& beliefs_to_camera,
                     const Eigen::Vector3d& position, const Eigen::Vector3d& extent, const Eigen::Vector4d& orientation,
                     double slack) {
  if (!cloud.organized() || camera.fx <= 0 || camera.fy <= 0) return PlaceView::kUnknown;
  // Samples well inside the box: its centre and points a quarter of the
  // way to its sides, along the box's own axes (its z is the support's
  // normal; in a sensor-frame belief the frame's axes are the first
  // camera's, and its z is depth, not up).
  const double r = 0.25 * std::min(extent.x(), extent.y());
  const double hz = 0.25 * extent.z();
  const Eigen::Quaterniond q(orientation.w(), orientation.x(), orientation.y(), orientation.z());
  const Eigen::Matrix3d axes =
      q.norm() > 0.5 ? Eigen::Matrix3d(q.normalized().toRotationMatrix()) : Eigen::Matrix3d::Identity();
  // Not below the centre: rays through the bottom of an empty place meet
  // the table just behind it, too close to tell.
  const Eigen::Vector3d offsets[] = {{0, 0, 0}, {r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {0, 0, hz}};
  int empty = 0, occupied = 0;
  const double noise = std::max(0.02, 0.25 * std::min(extent.x(), extent.y()));
  const double tolerance = noise + slack;
  // A ray through the box's middle that reaches its lowest quarter (the
  // support beneath it) passed through where the box was. This holds
  // whatever the slack: a low object's empty place is otherwise only a few
  // centimetres in front of the table seen through it, within the pose's
  // doubt. (Heights are as certain as the support's normal, which the
  // motion estimate without poses aligns.)
  const Eigen::Isometry3d camera_to_beliefs = beliefs_to_camera.inverse();
  const Eigen::Vector3d up = axes.col(2);
  const double bottom = up.dot(position) - 0.5 * extent.z();
  // Only with the camera above the box: a box z pointing down would put
  // every point beneath its "bottom".
  const bool from_above = up.dot(camera_to_beliefs.translation() - position) > 0;
  const auto on_support = [&](const Eigen::Vector3f& measured) {
    return from_above && up.dot(camera_to_beliefs * measured.cast<double>()) - bottom < 0.25 * extent.z();
  };
  for (const auto& offset : offsets) {
    const Eigen::Vector3d p = beliefs_to_camera * (position + axes * offset);
    if (p.z() <= 0.05) continue;
    const long u = std::lround(camera.fx * p.x() / p.z() + camera.cx);
    const long v = std::lround(camera.fy * p.y() / p.z() + camera.cy);
    if (u < 0 || v < 0 || u >= cloud.width() || v >= cloud.height()) continue;
    const Eigen::Vector3f& measured = cloud.positions()[static_cast<std::size_t>(v) * cloud.width() + u];
    if (!PointCloud::IsValid(measured)) continue;
    // Seeing beyond a point inside the box means the box is not there.
    if (measured.z() > p.z() + tolerance || (measured.z() > p.z() + noise && on_support(measured))) {
      ++empty;
    } else {
      ++occupied;
    }
  }
  if (empty + occupied < 3) return PlaceView::kUnknown;
  return empty >= 0.7 * (empty + occupied) ? PlaceView::kEmpty : PlaceView::kOccupied;
}

}  // namespace percas::annotators::identity
