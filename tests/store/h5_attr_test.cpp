// The attribute helpers run files are written with: a new attribute is created, an existing one
// of any type is replaced, and the shared string and bool types give the same values in every
// file (they are made once per process and reused).
#include <gtest/gtest.h>

#include "h5.hpp"
#include "ilgm/core/error.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine::h5 {
namespace {

Handle new_file(const std::string& path) {
  return file_handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), path,
                     "create");
}

TEST(H5Attributes, WritingAnExistingAttributeReplacesItWhateverItsType) {
  auto lock = enter();
  test::TempDir dir;
  const std::string path = dir.path("replace.h5");
  Handle file = new_file(path);
  Handle root = open_group(file, "/", path);
  write_attr(root, "value", "first", path);
  EXPECT_EQ(read_attr_string(root, "value", path), "first");
  write_attr(root, "value", 2.5, path);  // a double where a string was
  EXPECT_DOUBLE_EQ(read_attr_double(root, "value", path), 2.5);
  write_attr(root, "value", std::string("third"), path);
  EXPECT_EQ(read_attr_string(root, "value", path), "third");
  EXPECT_EQ(H5Aget_num_attrs(root), 1);
}

TEST(H5Attributes, SharedStringAndBoolTypesGiveTheSameValuesInEveryFile) {
  auto lock = enter();
  test::TempDir dir;
  for (int i = 0; i < 3; ++i) {  // later files reuse the types the first one made
    const std::string path = dir.path("f" + std::to_string(i) + ".h5");
    {
      Handle file = new_file(path);
      Handle root = open_group(file, "/", path);
      write_attr(root, "text", "file " + std::to_string(i), path);
      write_attr(root, "list", std::vector<std::string>{"a", "bc", ""}, path);
      write_attr_bool(root, "flag", i % 2 == 1, path);
      file.close(path);
    }
    Handle file = file_handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), path, "open");
    Handle root = open_group(file, "/", path);
    EXPECT_EQ(read_attr_string(root, "text", path), "file " + std::to_string(i));
    Handle flag = attribute_handle(H5Aopen(root, "flag", H5P_DEFAULT), path, "open flag");
    Handle flag_type = type_handle(H5Aget_type(flag), path, "flag type");
    EXPECT_EQ(H5Tget_class(flag_type), H5T_ENUM);
    std::int8_t value = -1;
    ASSERT_GE(H5Aread(flag, H5T_NATIVE_INT8, &value), 0);
    EXPECT_EQ(value, i % 2);
    Handle list = attribute_handle(H5Aopen(root, "list", H5P_DEFAULT), path, "open list");
    Handle list_space = space_handle(H5Aget_space(list), path, "list space");
    EXPECT_EQ(H5Sget_simple_extent_npoints(list_space), 3);
  }
}

}  // namespace
}  // namespace ilgm::engine::h5
