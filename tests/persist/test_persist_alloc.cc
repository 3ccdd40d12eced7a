// Loading a map fills the stores PirfNav took at Init and allocates
// nothing else; a refused load and a save allocate nothing either (the
// onboard app saves every N frames). Counted over the whole process
// (malloc & co. and operator new, see alloc_count.h).
#include <doctest/doctest.h>

#include "alloc_count.h"
#include "persist_util.h"

namespace pirfnav::test {

TEST_CASE("Load (file and memory), refused loads and Save do not allocate") {
  const std::string dir = TempDir();
  const std::string path = dir + "/alloc.map";
  // 0: float store; 1: PIRF index; 2: index reshaped by forgetting and
  // model update (both save the tree: INDX).
  for (int kind = 0; kind <= 2; ++kind) {
    CAPTURE(kind);
    const bool indexed = kind > 0;
    Config config;
    config.virtual_capacity = 60;
    config.pirf_index = indexed;
    config.max_keypoints = 200;
    if (kind == 2) {
      config.max_stored_pirfs = 2500;
      config.forget_policy = 1;
      config.model_update = true;
    }
    const Sequence seq = RouteSequence(indexed);
    auto file = std::make_unique<MapFile>();
    PirfNav source, target;
    REQUIRE(source.Init(config).ok());
    REQUIRE(target.Init(config).ok());
    std::vector<FrameResult> results;
    results.reserve(seq.size());
    REQUIRE(Run(&source, seq, 0, 100, &results).ok());
    const std::vector<std::uint8_t> bytes = StateBytes(source, dir);
    std::vector<std::uint8_t> corrupt = bytes;
    corrupt[corrupt.size() / 2] ^= 1;
    // A tree the INDX check refuses (its CRCs made right): a leaf's first id.
    std::vector<std::uint8_t> bad_tree = bytes;
    const std::vector<SectionAt> sections = Sections(bytes);
    REQUIRE(sections.back().tag == (indexed ? "INDX" : "TRCK"));
    if (indexed) {
      const SectionAt& indx = sections.back();
      const std::uint8_t* p = bytes.data() + indx.payload;
      const std::size_t levels = indx.payload + 44 +
          4 * ((persist::LoadLe32(p + 12) - persist::LoadLe32(p + 28)) +
               (persist::LoadLe32(p + 16) - persist::LoadLe32(p + 32)));
      bad_tree[levels + persist::LoadLe32(p + 16) + 2 + 128] ^= 1;
      FixSectionCrcs(&bad_tree, indx);
    }

    long before = pirfnav_test::Allocations();
    const Status saved = file->Save(source, path.c_str());
    CHECK(pirfnav_test::Allocations() == before);
    REQUIRE_MESSAGE(saved.ok(), saved.message());

    before = pirfnav_test::Allocations();
    const Status from_file = file->Load(path.c_str(), &target);
    const Status from_memory = file->LoadFromMemory(bytes.data(), bytes.size(), &target);
    const Status refused = file->LoadFromMemory(corrupt.data(), corrupt.size(), &target);
    const Status truncated = file->LoadFromMemory(bytes.data(), bytes.size() / 3, &target);
    const Status tree = file->LoadFromMemory(bad_tree.data(), bad_tree.size(), &target);
    CHECK(pirfnav_test::Allocations() == before);
    CHECK(tree.ok() == !indexed);
    CHECK_MESSAGE(from_file.ok(), from_file.message());
    CHECK_MESSAGE(from_memory.ok(), from_memory.message());
    CHECK_FALSE(refused.ok());
    CHECK_FALSE(truncated.ok());
    CHECK(target.map().size() == source.map().size());
    if (indexed) CHECK(target.map().index()->Verify());
  }
}

}  // namespace pirfnav::test
