#include "storage/ply_header.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <set>

#include "core/error.hpp"

namespace rmgs::storage::detail {
namespace {

struct TypeName {
  const char* name;
  PlyType type;
};
// Both the classic and the sized spellings are legal PLY.
constexpr TypeName kTypeNames[] = {
    {"char", PlyType::kInt8},       {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
    {"uint8", PlyType::kUint8},     {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
    {"ushort", PlyType::kUint16},   {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
    {"int32", PlyType::kInt32},     {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
    {"float", PlyType::kFloat32},   {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
    {"float64", PlyType::kFloat64},
};

std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t'))
      ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t')
      ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

}  // namespace

std::size_t ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

const char* ply_type_name(PlyType t) {
  for (const auto& tn : kTypeNames)
    if (tn.type == t) return tn.name;
  return "?";
}

const char* ply_format_name(PlyFormat f) {
  switch (f) {
    case PlyFormat::kAscii:
      return "ascii";
    case PlyFormat::kBinaryLittleEndian:
      return "binary_little_endian";
    case PlyFormat::kBinaryBigEndian:
      return "binary_big_endian";
  }
  return "?";
}

void advise_huge_pages(void* p, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  const std::uintptr_t page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + page - 1) & ~(page - 1);
  const std::uintptr_t e = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(page - 1);
  if (bytes >= (std::size_t{2} << 20) && e > b)
    ::madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);  // a hint: failure is fine
#else
  (void)p;
  (void)bytes;
#endif
}

FileBytes::FileBytes(const std::string& path, std::size_t max_bytes) {
  const auto fail = [&](const char* what) {
    return core::InputError(path + ": " + what + ": " + std::strerror(errno));
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw fail("cannot open");
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    errno = EINVAL;
    throw fail("cannot read (not a regular file)");
  }
  file_size_ = static_cast<std::size_t>(st.st_size);
  size_ = std::min(file_size_, max_bytes);
  // Anonymous memory rather than new[]: page-aligned, so the huge-page hint covers it all.
  mapped_ = size_ + 1;
  void* m = ::mmap(nullptr, mapped_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) {
    ::close(fd);
    throw fail("cannot allocate the read buffer");
  }
  data_ = static_cast<char*>(m);
  advise_huge_pages(data_, mapped_);
  std::size_t got = 0;
  while (got < size_) {
    const ssize_t k = ::read(fd, data_ + got, size_ - got);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) {
      ::close(fd);
      ::munmap(data_, mapped_);
      if (k == 0) errno = EIO;  // the file shrank while being read
      throw fail("read failed");
    }
    got += static_cast<std::size_t>(k);
  }
  ::close(fd);
  data_[size_] = '\0';
}

FileBytes::~FileBytes() {
  if (data_) ::munmap(data_, mapped_);
}

bool PlyTokens::next(std::string_view& tok) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (space(*p_))
    ++p_;
  if (*p_ == '\0') return false;
  const char* s = p_;
  while (*p_ != '\0' && !space(*p_))
    ++p_;
  tok = std::string_view(s, static_cast<std::size_t>(p_ - s));
  return true;
}

bool parse_ply_number(std::string_view tok, double& out) {
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

int PlyElement::find(std::string_view n) const {
  for (std::size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == n) return static_cast<int>(i);
  return -1;
}

PlyHeader parse_ply_header(std::string_view data, const std::string& path) {
  const auto fail = [&](const std::string& what) -> core::InputError {
    return core::InputError(path + ": " + what);
  };
  const auto parse_type = [&](std::string_view s, int line_no) {
    for (const auto& tn : kTypeNames)
      if (s == tn.name) return tn.type;
    throw fail("header line " + std::to_string(line_no) + ": unknown property type '" +
               std::string(s) + "'");
  };

  PlyHeader h;
  std::size_t pos = 0;
  int line_no = 0;
  bool have_format = false;
  std::set<std::string> names;  // of the current element, to reject duplicates
  for (;;) {
    const std::size_t nl = data.find('\n', pos);
    if (nl == std::string_view::npos) {
      if (line_no == 0 && data.substr(0, 3) != "ply") throw fail("not a PLY file (no 'ply' magic)");
      throw fail("PLY header has no end_header line");
    }
    std::string_view line = data.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) {
      if (line != "ply") throw fail("not a PLY file (no 'ply' magic)");
      continue;
    }
    const auto tok = split_ws(line);
    if (tok.empty()) continue;
    const std::string where = "header line " + std::to_string(line_no) + ": ";
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "end_header") break;
    if (tok[0] == "format") {
      if (tok.size() != 3) throw fail(where + "malformed format line");
      if (tok[1] == "ascii") {
        h.format = PlyFormat::kAscii;
      } else if (tok[1] == "binary_little_endian") {
        h.format = PlyFormat::kBinaryLittleEndian;
      } else if (tok[1] == "binary_big_endian") {
        h.format = PlyFormat::kBinaryBigEndian;
      } else {
        throw fail(where + "unknown format '" + std::string(tok[1]) + "'");
      }
      have_format = true;
    } else if (tok[0] == "element") {
      if (tok.size() != 3) throw fail(where + "malformed element line");
      PlyElement e;
      e.name = std::string(tok[1]);
      const auto r = std::from_chars(tok[2].data(), tok[2].data() + tok[2].size(), e.count);
      if (r.ec != std::errc() || r.ptr != tok[2].data() + tok[2].size())
        throw fail(where + "bad element count '" + std::string(tok[2]) + "'");
      h.elements.push_back(std::move(e));
      names.clear();
    } else if (tok[0] == "property") {
      if (h.elements.empty()) throw fail(where + "property before any element");
      PlyElement& e = h.elements.back();
      PlyProperty p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.is_list = true;
        p.count_type = parse_type(tok[2], line_no);
        p.type = parse_type(tok[3], line_no);
        p.name = std::string(tok[4]);
        e.has_list = true;
      } else if (tok.size() == 3) {
        p.type = parse_type(tok[1], line_no);
        p.name = std::string(tok[2]);
        p.offset = e.stride;
        e.stride += ply_type_size(p.type);
      } else {
        throw fail(where + "malformed property line");
      }
      if (!names.insert(p.name).second)
        throw fail(where + "duplicate property '" + p.name + "' in element '" + e.name + "'");
      e.properties.push_back(std::move(p));
    } else {
      throw fail(where + "unknown keyword '" + std::string(tok[0]) + "'");
    }
  }
  if (!have_format) throw fail("PLY header has no format line");
  h.header_bytes = pos;
  return h;
}

}  // namespace rmgs::storage::detail
