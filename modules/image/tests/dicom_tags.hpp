// Rewrites tags of DICOM files a test wrote, the way a scanner, a damaged copy or an anonymiser leaves
// them (for the image tests and tests/readers/write_test_dicom).
#pragma once

#include <gdcmReader.h>
#include <gdcmWriter.h>

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string>

namespace volmesh::test_support {

// Sets one string tag of `file` to `value` (padded to even length, as DICOM requires); false if the file
// cannot be read or written.
inline bool set_dicom_tag(const std::filesystem::path& file, std::uint16_t group, std::uint16_t element, std::string value) {
  if (value.size() % 2) value += ' ';
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  if (!reader.Read()) return false;
  gdcm::DataSet& data = reader.GetFile().GetDataSet();
  gdcm::DataElement e = data.GetDataElement(gdcm::Tag(group, element));
  e.SetByteValue(value.data(), static_cast<std::uint32_t>(value.size()));
  data.Replace(e);
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(file.c_str());
  return writer.Write();
}

// Removes tags from `file` (a slice made into a non-image object by removing its pixels, say).
inline bool remove_dicom_tags(const std::filesystem::path& file, std::initializer_list<gdcm::Tag> tags) {
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  if (!reader.Read()) return false;
  for (const gdcm::Tag& tag : tags) reader.GetFile().GetDataSet().Remove(tag);
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(file.c_str());
  return writer.Write();
}

}  // namespace volmesh::test_support
