// The run-file writer's own shuffle and deflate (src/store/chunk_filter.hpp): libhdf5's
// shuffle layout, streams in the zlib format that zlib's inflate (libhdf5's deflate filter)
// reads back, one compressor per level reused across chunks, and chunks that would not get
// smaller refused.
#include <gtest/gtest.h>
#include <zlib.h>

#include <thread>
#include <vector>

#include "chunk_filter.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/core/rng.hpp"

namespace ilgm::engine {
namespace {

using Bytes = std::vector<unsigned char>;

TEST(ChunkFilter, ShuffleGroupsTheBytesOfEveryElementByPosition) {
  // three 4-byte elements and one byte left over, which stays at the end
  const Bytes in{0, 1, 2, 3, 10, 11, 12, 13, 20, 21, 22, 23, 99};
  Bytes out(in.size());
  shuffle_bytes(in.data(), in.size(), 4, out.data());
  EXPECT_EQ(out, (Bytes{0, 10, 20, 1, 11, 21, 2, 12, 22, 3, 13, 23, 99}));
  shuffle_bytes(in.data(), in.size(), 1, out.data());  // one-byte elements: as they are
  EXPECT_EQ(out, in);
}

/// What zlib's inflate (libhdf5's deflate filter reading a chunk) makes of `stream`, which must
/// inflate to exactly `n` bytes.
Bytes inflated(const unsigned char* stream, std::size_t size, std::size_t n) {
  Bytes back(n + 1);  // one byte more: a stream of more than n bytes shows as n + 1
  uLongf back_size = static_cast<uLongf>(back.size());
  EXPECT_EQ(uncompress(back.data(), &back_size, stream, static_cast<uLong>(size)), Z_OK);
  back.resize(back_size);
  return back;
}

Bytes repetitive(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  Bytes b(n);
  for (std::size_t i = 0; i < n; ++i)
    b[i] = static_cast<unsigned char>(i % 97 == 0 ? rng.next_u32() : i % 7);
  return b;
}

TEST(ChunkFilter, DeflateMakesZlibStreamsThatInflateBackWithOneCompressorPerLevel) {
  Deflater deflater;
  // levels change and repeat: each level's compressor is reused, never carries state over
  for (const int level : {1, 1, 6, 6, 1, 9}) {
    for (const std::uint64_t seed : {1u, 2u}) {
      SCOPED_TRACE("level " + std::to_string(level) + ", seed " + std::to_string(seed));
      const Bytes in = repetitive(48000, seed);
      ASSERT_TRUE(deflater.compress(in.data(), in.size(), level, "test"));
      ASSERT_GE(deflater.size(), 2u);
      EXPECT_EQ(deflater.data()[0], 0x78);  // zlib header: deflate, 32 KiB window
      EXPECT_EQ((deflater.data()[0] * 256 + deflater.data()[1]) % 31, 0);  // header check bits
      EXPECT_LT(deflater.size(), in.size() / 4);
      EXPECT_EQ(inflated(deflater.data(), deflater.size(), in.size()), in);
    }
  }
  // a higher level compresses this input no worse
  const Bytes in = repetitive(48000, 7);
  ASSERT_TRUE(deflater.compress(in.data(), in.size(), 1, "test"));
  const std::size_t at_1 = deflater.size();
  ASSERT_TRUE(deflater.compress(in.data(), in.size(), 9, "test"));
  EXPECT_LE(deflater.size(), at_1);
  // one per thread: the same one again on this thread, another one on a second thread
  const Deflater* here = &thread_deflater();
  const Deflater* there = nullptr;
  std::thread([&] { there = &thread_deflater(); }).join();
  EXPECT_EQ(&thread_deflater(), here);
  EXPECT_NE(there, here);
}

TEST(ChunkFilter, DeflateRefusesWhatItWouldNotMakeSmaller) {
  Rng rng(5);
  Bytes noise(4096);
  for (auto& b : noise) b = static_cast<unsigned char>(rng.next_u32());
  Deflater deflater;
  EXPECT_FALSE(deflater.compress(noise.data(), noise.size(), 1, "test"));
  EXPECT_FALSE(deflater.compress(noise.data(), noise.size(), 9, "test"));
  // and the compressor is still good for the next chunk, a smaller one
  const Bytes in = repetitive(2048, 3);
  ASSERT_TRUE(deflater.compress(in.data(), in.size(), 9, "test"));
  EXPECT_LT(deflater.size(), in.size());
  EXPECT_EQ(inflated(deflater.data(), deflater.size(), in.size()), in);
}

TEST(ChunkFilter, DeflateOutsideLevels1To9OrOfNothingIsAnErrorNamingTheDataset) {
  Deflater deflater;
  const Bytes in = repetitive(100, 1);
  for (const int level : {0, 10, -1}) {
    try {
      deflater.compress(in.data(), in.size(), level, "f.h5: /weights/W_AH");
      ADD_FAILURE() << "level " << level << " accepted";
    } catch (const RunError& e) {
      EXPECT_NE(std::string(e.what()).find("f.h5: /weights/W_AH"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(deflater.compress(in.data(), 0, 1, "f.h5"), RunError);
}

}  // namespace
}  // namespace ilgm::engine
