// "did you mean": ilgm/core/suggest.hpp.
#include "ilgm/core/suggest.hpp"

#include <gtest/gtest.h>

namespace ilgm {
namespace {

TEST(Suggest, EditDistance) {
  EXPECT_EQ(edit_distance("", ""), 0u);
  EXPECT_EQ(edit_distance("abc", ""), 3u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("Randomnes", "Randomness"), 1u);
  EXPECT_EQ(edit_distance("trails", "trials"), 2u);  // a transposition is two edits
  EXPECT_EQ(edit_distance("ABC", "abc"), 3u);        // case-sensitive
}

TEST(Suggest, NearestIsCaseInsensitiveFirstOfEqualsAndOnlyWhenClose) {
  const std::vector<std::string> keys{"Randomness", "MAXROTATE", "eta", "Randomize"};
  EXPECT_EQ(nearest("Randomnes", keys), "Randomness");
  EXPECT_EQ(nearest("randomness", keys), "Randomness");
  EXPECT_EQ(nearest("maxrotate", keys), "MAXROTATE");
  EXPECT_EQ(nearest("et", keys), "eta");
  EXPECT_EQ(nearest("replicates", keys), "");  // nothing close: no suggestion
  EXPECT_EQ(nearest("x", {}), "");
  EXPECT_EQ(nearest("SE5", {"SE2", "SE4"}), "SE2");  // the first of equals
  EXPECT_EQ(did_you_mean("--thread", {"--threads", "--shard"}), " (did you mean '--threads'?)");
  EXPECT_EQ(did_you_mean("--frobnicate", {"--threads", "--shard"}), "");
}

}  // namespace
}  // namespace ilgm
