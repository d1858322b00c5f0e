// The run-file writer's own shuffle and deflate (src/engine/chunk_filter.hpp): libhdf5's
// shuffle layout, zlib's format as compress2 (libhdf5's deflate filter) writes it, one stream
// reused across chunks and levels, and chunks that would not get smaller refused.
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

/// zlib's one-call compress2 at `level`: what libhdf5's deflate filter stores for `in`.
Bytes compress2_of(const Bytes& in, int level) {
  uLongf size = compressBound(static_cast<uLong>(in.size()));
  Bytes out(size);
  EXPECT_EQ(compress2(out.data(), &size, in.data(), static_cast<uLong>(in.size()), level), Z_OK);
  out.resize(size);
  return out;
}

Bytes repetitive(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  Bytes b(n);
  for (std::size_t i = 0; i < n; ++i)
    b[i] = static_cast<unsigned char>(i % 97 == 0 ? rng.next_u32() : i % 7);
  return b;
}

TEST(ChunkFilter, DeflateWritesWhatCompress2WritesWithOneStreamForEveryChunk) {
  Deflater deflater;
  // levels change and repeat: the stream is reset or made anew, never carries state over
  for (const int level : {1, 1, 6, 6, 1, 9}) {
    for (const std::uint64_t seed : {1u, 2u}) {
      SCOPED_TRACE("level " + std::to_string(level) + ", seed " + std::to_string(seed));
      const Bytes in = repetitive(48000, seed);
      ASSERT_TRUE(deflater.compress(in.data(), in.size(), level, "test"));
      const Bytes out(deflater.data(), deflater.data() + deflater.size());
      EXPECT_EQ(out, compress2_of(in, level));
      EXPECT_LT(out.size(), in.size() / 4);
      Bytes back(in.size());
      uLongf back_size = static_cast<uLongf>(back.size());
      ASSERT_EQ(uncompress(back.data(), &back_size, out.data(), static_cast<uLong>(out.size())),
                Z_OK);
      EXPECT_EQ(back, in);
    }
  }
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
  // and the stream is still good for the next chunk, a smaller one
  const Bytes in = repetitive(2048, 3);
  ASSERT_TRUE(deflater.compress(in.data(), in.size(), 9, "test"));
  EXPECT_EQ(Bytes(deflater.data(), deflater.data() + deflater.size()), compress2_of(in, 9));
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
