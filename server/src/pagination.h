#ifndef D2DELTA_SERVER_SRC_PAGINATION_H_
#define D2DELTA_SERVER_SRC_PAGINATION_H_

// Internal: AIP-158 pagination for every List call (docs/api.md
// "Pagination"). A page token names the key of the last item returned, so a
// page boundary stays put when items are added or deleted in between (an
// offset would skip or repeat them); it is opaque to clients (web-safe
// base64) and tied to its list.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/strings/strip.h"
#include "d2delta/util/error_info.h"

namespace d2delta::server::internal {

/// The largest page, and the page size of a request that sets none.
inline constexpr int32_t kMaxPageSize = 1000;

/// A check word over a token's text (FNV-1a, 32 bit): a token cut short or
/// edited is refused instead of naming another position.
inline std::string PageTokenCheck(absl::string_view text) {
  uint32_t h = 2166136261u;
  for (const char ch : text) {
    h = (h ^ static_cast<uint8_t>(ch)) * 16777619u;
  }
  return absl::StrCat(absl::Hex(h, absl::kZeroPad8));
}

inline std::string PageKeyText(uint64_t key) { return absl::StrCat(key); }
inline const std::string& PageKeyText(const std::string& key) { return key; }
inline bool ParsePageKey(absl::string_view text, uint64_t* key) {
  return absl::SimpleAtoi(text, key);
}
inline bool ParsePageKey(absl::string_view text, std::string* key) {
  *key = std::string(text);
  return !key->empty();
}

/// Keeps in `items` (in list order, keys strictly increasing, or strictly
/// decreasing when `descending`) the page that `page_token` asks for, at
/// most `page_size` items (0: kMaxPageSize; above it: kMaxPageSize), and
/// sets `next_page_token` ("" on the last page). `list` names the list in
/// the token ("motions"), so a token of one list is refused by another.
/// @return INVALID_ARGUMENT naming page_size or page_token.
template <typename T, typename KeyOf>
absl::Status TakePage(std::vector<T>* items, KeyOf key_of, bool descending,
                      int32_t page_size, const std::string& page_token,
                      absl::string_view list, std::string* next_page_token) {
  using Key = std::decay_t<decltype(key_of(items->front()))>;
  next_page_token->clear();
  if (page_size < 0) {
    return util::Error(
        absl::InvalidArgumentError(absl::StrCat("page_size = ", page_size,
                                                " must be >= 0 (0: up to ",
                                                kMaxPageSize, ")")),
        util::kReasonInvalidValue,
        {{util::kMetaValue, absl::StrCat(page_size)}, {util::kMetaLimit, "0"}},
        "page_size");
  }
  const size_t size = static_cast<size_t>(
      page_size == 0 || page_size > kMaxPageSize ? kMaxPageSize : page_size);
  size_t begin = 0;
  if (!page_token.empty()) {
    std::string text;
    Key after{};
    absl::string_view rest, check;
    if (absl::WebSafeBase64Unescape(page_token, &text) && text.size() > 9 &&
        text[text.size() - 9] == '/') {
      rest = absl::string_view(text).substr(0, text.size() - 9);
      check = absl::string_view(text).substr(text.size() - 8);
    }
    if (check != PageTokenCheck(rest) ||
        !absl::ConsumePrefix(&rest, absl::StrCat(list, "/")) ||
        !ParsePageKey(rest, &after)) {
      return util::Error(
          absl::InvalidArgumentError(absl::StrCat(
              "page_token \"", page_token,
              "\" is not a page token of this list (", list,
              "): pass next_page_token from the previous page unchanged")),
          util::kReasonInvalidValue, {{util::kMetaValue, page_token}},
          "page_token");
    }
    while (begin < items->size() &&
           (descending ? !(key_of((*items)[begin]) < after)
                       : !(after < key_of((*items)[begin])))) {
      ++begin;
    }
  }
  const size_t end = std::min(items->size(), begin + size);
  if (end < items->size()) {
    const std::string text =
        absl::StrCat(list, "/", PageKeyText(key_of((*items)[end - 1])));
    *next_page_token = absl::WebSafeBase64Escape(
        absl::StrCat(text, "/", PageTokenCheck(text)));
  }
  items->erase(items->begin() + static_cast<std::ptrdiff_t>(end), items->end());
  items->erase(items->begin(),
               items->begin() + static_cast<std::ptrdiff_t>(begin));
  return absl::OkStatus();
}

/// The keys of the page of a map (sorted by key) that the request asks for:
/// TakePage on its keys.
template <typename Map>
absl::StatusOr<std::vector<typename Map::key_type>> PageOfKeys(
    const Map& map, int32_t page_size, const std::string& page_token,
    absl::string_view list, std::string* next_page_token) {
  using Key = typename Map::key_type;
  std::vector<Key> keys;
  keys.reserve(map.size());
  for (const auto& entry : map) keys.push_back(entry.first);
  absl::Status s = TakePage(
      &keys, [](const Key& k) -> const Key& { return k; },
      /*descending=*/false, page_size, page_token, list, next_page_token);
  if (!s.ok()) return s;
  return keys;
}

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_PAGINATION_H_
