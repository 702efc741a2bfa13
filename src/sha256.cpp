#include "tcal/sha256.hpp"

#include <openssl/evp.h>

#include <array>
#include <fstream>
#include <iostream>
#include <streambuf>

#include "tcal/error.hpp"
#include "tcal/input_file.hpp"

namespace tcal {

// The digest is libcrypto's (OpenSSL's EVP interface, the one not deprecated
// in OpenSSL 3): Debian's, maintained and fast, rather than tcal's own.
struct Sha256::State {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  ~State() { EVP_MD_CTX_free(ctx); }
};

namespace {
// libcrypto fails only when it cannot allocate or finds no SHA-256.
void check(int ok, const char* what) {
  if (ok != 1) throw Error(std::string("SHA-256 (OpenSSL): ") + what + " failed");
}
}  // namespace

Sha256::Sha256() : state_(std::make_unique<State>()) {
  check(state_->ctx != nullptr, "EVP_MD_CTX_new");
  check(EVP_DigestInit_ex(state_->ctx, EVP_sha256(), nullptr), "EVP_DigestInit_ex");
}

Sha256::~Sha256() = default;
Sha256::Sha256(Sha256&&) noexcept = default;
Sha256& Sha256::operator=(Sha256&&) noexcept = default;

void Sha256::update(const void* data, std::size_t n) {
  check(EVP_DigestUpdate(state_->ctx, data, n), "EVP_DigestUpdate");
}

std::string Sha256::hex() const {
  // The digest of the bytes so far, from a copy: more may follow.
  State copy;
  check(copy.ctx != nullptr, "EVP_MD_CTX_new");
  check(EVP_MD_CTX_copy_ex(copy.ctx, state_->ctx), "EVP_MD_CTX_copy_ex");
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  check(EVP_DigestFinal_ex(copy.ctx, md, &len), "EVP_DigestFinal_ex");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int k = 0; k < len; ++k) {
    out += hex[md[k] >> 4];
    out += hex[md[k] & 0xF];
  }
  return out;
}

std::string sha256_hex(std::string_view data) {
  Sha256 h;
  h.update(data.data(), data.size());
  return h.hex();
}

namespace {

/// Passes the bytes of another streambuf through, hashing each chunk as it
/// is handed to the reader.
class HashingBuf : public std::streambuf {
 public:
  HashingBuf(std::streambuf* source, Sha256& hash) : source_(source), hash_(hash) {}

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    const std::streamsize n =
        source_->sgetn(buf_.data(), static_cast<std::streamsize>(buf_.size()));
    if (n <= 0) return traits_type::eof();
    hash_.update(buf_.data(), static_cast<std::size_t>(n));
    setg(buf_.data(), buf_.data(), buf_.data() + n);
    return traits_type::to_int_type(*gptr());
  }

 private:
  std::streambuf* source_;
  Sha256& hash_;
  std::array<char, 1 << 16> buf_;
};

}  // namespace

struct HashingInput::Impl {
  std::ifstream file;
  Sha256 hash;
  std::unique_ptr<HashingBuf> buf;
  std::unique_ptr<std::istream> in;
};

HashingInput::HashingInput(const std::string& path)
    : source_(path == "-" ? "<stdin>" : path), impl_(std::make_unique<Impl>()) {
  std::streambuf* raw = std::cin.rdbuf();
  if (path != "-") {
    impl_->file = open_input_file(path);
    raw = impl_->file.rdbuf();
  }
  impl_->buf = std::make_unique<HashingBuf>(raw, impl_->hash);
  impl_->in = std::make_unique<std::istream>(impl_->buf.get());
}

HashingInput::~HashingInput() = default;

std::istream& HashingInput::stream() {
  return *impl_->in;
}

std::string HashingInput::sha256_hex() const {
  return impl_->hash.hex();
}

std::string sha256_file_hex(const std::string& path) {
  return sha256_hex(read_text_file(path));
}

}  // namespace tcal
