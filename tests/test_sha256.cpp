// SHA-256 against FIPS 180-4 vectors, incrementally, and hashed while read.
#include "tcal/sha256.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace {

TEST(Sha256, FipsVectors) {
  EXPECT_EQ(tcal::sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(tcal::sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(tcal::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(tcal::sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, IncrementalInAnyPiecesIsTheSame) {
  std::string data;
  for (int k = 0; k < 5000; ++k) data += static_cast<char>((k * 7919) & 0xFF);
  const std::string whole = tcal::sha256_hex(data);
  for (const std::size_t piece : {1u, 3u, 55u, 63u, 64u, 65u, 1000u}) {
    tcal::Sha256 h;
    for (std::size_t at = 0; at < data.size(); at += piece)
      h.update(data.data() + at, std::min(piece, data.size() - at));
    EXPECT_EQ(h.hex(), whole) << piece;
  }
}

class HashingInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string t = (std::filesystem::temp_directory_path() / "tcal-sha-XXXXXX").string();
    ASSERT_NE(::mkdtemp(t.data()), nullptr);
    dir_ = t;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(HashingInputTest, FileDigestMatchesSha256sum) {
  const std::string p = (dir_ / "in.csv").string();
  std::string text;
  for (int k = 0; k < 20000; ++k) text += "row," + std::to_string(k) + "\n";
  std::ofstream(p) << text;
  tcal::HashingInput in(p);
  std::string line, back;
  while (std::getline(in.stream(), line)) back += line + "\n";
  EXPECT_EQ(back, text);
  // An independent reference: coreutils' sha256sum.
  FILE* f = ::popen(("sha256sum '" + p + "'").c_str(), "r");
  ASSERT_NE(f, nullptr);
  char digest[65] = {};
  ASSERT_EQ(std::fread(digest, 1, 64, f), 64u);
  ::pclose(f);
  EXPECT_EQ(in.sha256_hex(), std::string(digest));
  EXPECT_EQ(in.source(), p);
}

TEST_F(HashingInputTest, FifoIsReadOnceAndHashed) {
  const std::string p = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  const std::string text = "a,b\n1,2\n3,4\n";
  std::thread writer([&] { std::ofstream(p) << text; });
  tcal::HashingInput in(p);
  std::ostringstream got;
  got << in.stream().rdbuf();
  writer.join();
  EXPECT_EQ(got.str(), text);
  EXPECT_EQ(in.sha256_hex(), tcal::sha256_hex(text));
}

}  // namespace
