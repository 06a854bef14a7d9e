#include <cctype>

#include "common/episodes/episode.h"

namespace law::episodes {

core::Result<Vocabulary> Vocabulary::FromWords(std::vector<std::string> words) {
  if (words.size() < 2 || words[kPad] != "<pad>" || words[kUnk] != "<unk>")
    return core::Status::Corruption("vocabulary must start with <pad>, <unk> (got {} words, first '{}')", words.size(),
                                    words.empty() ? "" : words[0]);
  Vocabulary v;
  v.words_ = std::move(words);
  for (int i = 0; i < static_cast<int>(v.words_.size()); ++i)
    if (!v.index_.emplace(v.words_[i], i).second)
      return core::Status::Corruption("vocabulary lists '{}' twice (index {})", v.words_[i], i);
  return v;
}

int Vocabulary::Lookup(const std::string& word, int* unknown) const {
  auto it = index_.find(word);
  if (it != index_.end()) return it->second;
  if (unknown) ++*unknown;
  return kUnk;
}

namespace {
// Python's \w on ASCII plus '-'; bytes of multi-byte UTF-8 characters count as word characters.
bool IsWordChar(unsigned char c) { return std::isalnum(c) || c == '_' || c == '-' || c >= 0x80; }
}  // namespace

std::vector<std::string> Vocabulary::Tokenize(const std::string& text) {
  std::string s;
  s.reserve(text.size() + 8);
  for (unsigned char c : text) s.push_back(static_cast<char>(std::tolower(c)));
  std::string spaced;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "'s") == 0) spaced += " ";
    spaced.push_back(s[i]);
  }
  std::string cleaned;
  for (char c : spaced)
    if (c != ',' && c != '?') cleaned.push_back(c);
  // Alternating runs of word and non-word characters; each run stripped of spaces.
  std::vector<std::string> tokens;
  size_t i = 0;
  while (i < cleaned.size()) {
    bool word = IsWordChar(static_cast<unsigned char>(cleaned[i]));
    size_t j = i;
    while (j < cleaned.size() && IsWordChar(static_cast<unsigned char>(cleaned[j])) == word) ++j;
    std::string run = cleaned.substr(i, j - i);
    size_t a = run.find_first_not_of(" \t\n\r\f\v"), b = run.find_last_not_of(" \t\n\r\f\v");
    if (a != std::string::npos) tokens.push_back(run.substr(a, b - a + 1));
    i = j;
  }
  return tokens;
}

std::vector<int> Vocabulary::Encode(const std::string& text, size_t length, int* unknown) const {
  std::vector<int> ids;
  for (const auto& t : Tokenize(text)) ids.push_back(Lookup(t, unknown));
  if (length > 0) {
    if (ids.size() > length) ids.resize(length);
    ids.resize(length, kPad);
  }
  return ids;
}

}  // namespace law::episodes
