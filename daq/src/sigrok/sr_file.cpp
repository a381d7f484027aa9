// SPDX-License-Identifier: GPL-3.0-or-later
// The zip directory and metadata of a sigrok session file, read with libzip before
// libsigrok opens it, so that a bad file is one sentence naming what is wrong.
#include <zip.h>

#include <algorithm>
#include <map>
#include <memory>

#include <fmt/format.h>

#include "rlgc/daq/sigrok/sigrok_source.hpp"

namespace rlgc::sigrok {
namespace {

/// Larger metadata than this is not a sigrok file's (a few hundred bytes in practice).
constexpr zip_uint64_t kMaxMetadataBytes = 1 << 20;

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
using Zip = std::unique_ptr<zip_t, ZipCloser>;

std::optional<std::string> read_member(zip_t* z, const char* name, const std::string& path) {
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(z, name, 0, &st) != 0) return std::nullopt;
  if (st.size > kMaxMetadataBytes) throw SigrokError(fmt::format("{}: '{}' is {} bytes: not a sigrok session file", path, name, st.size));
  zip_file_t* f = zip_fopen(z, name, 0);
  if (f == nullptr) throw SigrokError(fmt::format("{}: '{}' cannot be read: {}", path, name, zip_strerror(z)));
  std::string text(static_cast<std::size_t>(st.size), '\0');
  const zip_int64_t got = zip_fread(f, text.data(), st.size);
  zip_fclose(f);
  if (got < 0 || static_cast<zip_uint64_t>(got) != st.size) {
    throw SigrokError(fmt::format("{}: '{}' is damaged (read {} of {} bytes)", path, name, got, st.size));
  }
  return text;
}

}  // namespace

SrFileContents inspect_sr_file(const std::string& path) {
  int err = 0;
  Zip z(zip_open(path.c_str(), ZIP_RDONLY, &err));
  if (!z) {
    if (err == ZIP_ER_NOZIP) throw SigrokError(fmt::format("{}: not a sigrok session file (not a zip archive)", path));
    zip_error_t e;
    zip_error_init_with_code(&e, err);
    const std::string why = zip_error_strerror(&e);
    zip_error_fini(&e);
    throw SigrokError(fmt::format("{}: cannot open: {}", path, why));
  }
  SrFileContents c;
  const auto version = read_member(z.get(), "version", path);
  if (!version) throw SigrokError(fmt::format("{}: a zip without 'version': not a sigrok session file", path));
  const std::string v = version->substr(0, version->find_first_of("\r\n"));
  if (v == "1") {
    c.version = 1;
  } else if (v == "2") {
    c.version = 2;
  } else {
    throw SigrokError(fmt::format("{}: sigrok session file version '{}' is not one rlgc reads (1 or 2)", path, v));
  }
  const auto metadata = read_member(z.get(), "metadata", path);
  if (!metadata) throw SigrokError(fmt::format("{}: a zip without 'metadata': not a sigrok session file", path));
  c.metadata = parse_sr_metadata(*metadata, path);

  // The data: "logic-1" whole, or chunks "logic-1-1", "logic-1-2", … (libsigrok reads them
  // in order and stops at the first one missing).
  std::map<std::uint64_t, zip_uint64_t> numbered;
  zip_uint64_t whole = 0;
  bool has_whole = false;
  const zip_int64_t entries = zip_get_num_entries(z.get(), 0);
  const std::string prefix = c.metadata.capturefile + "-";
  for (zip_int64_t i = 0; i < entries; ++i) {
    zip_stat_t st;
    if (zip_stat_index(z.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0 || st.name == nullptr) continue;
    const std::string name = st.name;
    if (name == c.metadata.capturefile) {
      has_whole = true;
      whole = st.size;
    } else if (name.starts_with(prefix)) {
      const std::string n = name.substr(prefix.size());
      if (!n.empty() && std::all_of(n.begin(), n.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
        numbered[std::stoull(n)] = st.size;
      }
    }
  }
  zip_uint64_t bytes = 0;
  if (has_whole) {
    c.chunks.push_back(c.metadata.capturefile);
    bytes = whole;
  } else {
    std::uint64_t expect = 1;
    zip_uint64_t after = 0;
    for (const auto& [n, size] : numbered) {
      if (c.missing_chunk.empty() && n != expect) c.missing_chunk = fmt::format("{}{}", prefix, expect);
      if (!c.missing_chunk.empty()) {
        after += size;
        continue;
      }
      c.chunks.push_back(fmt::format("{}{}", prefix, n));
      bytes += size;
      ++expect;
    }
    c.samples_after_missing = after / c.metadata.unitsize;
  }
  if (c.chunks.empty()) {
    throw SigrokError(fmt::format("{}: no logic data ('{}' or '{}1' is missing)", path, c.metadata.capturefile, prefix));
  }
  if (bytes % c.metadata.unitsize != 0) {
    throw SigrokError(fmt::format("{}: the logic data ({} bytes) is not a whole number of {}-byte samples", path, bytes,
                                  c.metadata.unitsize));
  }
  c.samples = bytes / c.metadata.unitsize;
  return c;
}

}  // namespace rlgc::sigrok
