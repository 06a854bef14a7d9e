// Test fixtures: hand-built meshes whose answers can be worked out on paper,
// and access to the real R2R files and third-party scenes under ../shared/data.
#pragma once

#include <set>
#include <string>

#include "common/scene/mesh.h"

namespace law::testing {

// A floor quad [x0, x1] x [z0, z1] at height y, facing up, category floor.
void AddFloor(scene::Mesh* m, float x0, float z0, float x1, float z1, float y = 0.0f, int room = 0);
// A closed box room: floor, four walls 0.1 m thick (inner faces on the rectangle), ceiling at 2.5 m.
scene::Mesh BoxRoom(float x0, float z0, float x1, float z1);

std::string SharedDataDir();
// A file of the real VLN-CE R2R data, e.g. R2RPath("val_seen/val_seen.json.gz").
std::string R2RPath(const std::string& rel);
// A glTF scene from another project (habitat-sim's test assets), e.g. ThirdPartyScenePath("plane.glb").
std::string ThirdPartyScenePath(const std::string& file);
// instruction_vocab.word_list of val_seen (the R2R vocabulary, 2504 words).
std::set<std::string> R2RVocabulary();
// Bytes of a gzip file.
std::string ReadGzip(const std::string& path);

}  // namespace law::testing
