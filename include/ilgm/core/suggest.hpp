// ilgm/core/suggest.hpp — "did you mean": the candidate nearest to a misspelt name.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace ilgm {

/// Levenshtein distance (insertions, deletions, substitutions each cost 1), case-sensitive.
std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate nearest to `name` by case-insensitive edit distance (the first of equals), or
/// "" when there is none or even the nearest is too far to be a misspelling: more than
/// max(2, |name| / 3) edits (so 'replicates' suggests no configuration key, 'Randomnes' suggests
/// 'Randomness').
std::string nearest(std::string_view name, const std::vector<std::string>& candidates);

/// " (did you mean 'X'?)" for the nearest candidate, or "" when nearest() finds none.
std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates);

}  // namespace ilgm
