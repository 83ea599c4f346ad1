// The only file in medspring that includes ITK (see itk_bridge.hpp for why it sees no Eigen).
#include "medspring/image/itk_bridge.hpp"

#include <itkGDCMImageIO.h>
#include <itkGDCMImageIOFactory.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageIOFactory.h>
#include <itkImageSeriesReader.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIOFactory.h>
#include <itkNiftiImageIOFactory.h>
#include <itkNrrdImageIOFactory.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "medspring/core/error.hpp"

namespace medspring::itk_bridge {

namespace {

void register_io_factories() {
  static const bool kRegistered = [] {
    // medspring reports problems itself, as one line naming the input; ITK's own warnings
    // (printed to the terminal from deep inside a reader) would only add noise.
    itk::Object::GlobalWarningDisplayOff();
    itk::NiftiImageIOFactory::RegisterOneFactory();
    itk::NrrdImageIOFactory::RegisterOneFactory();
    itk::MetaImageIOFactory::RegisterOneFactory();
    itk::GDCMImageIOFactory::RegisterOneFactory();
    return true;
  }();
  (void)kRegistered;
}

// Sorted files of the largest DICOM series in a folder.
std::vector<std::string> dicom_series_files(const std::string& folder) {
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(true);
  names->SetDirectory(folder);
  const auto& uids = names->GetSeriesUIDs();
  if (uids.empty())
    throw InputError(folder,
                     "is a folder with no DICOM series; expected the DICOM slices of one volume");
  std::vector<std::string> best;
  for (const auto& uid : uids) {
    auto files = names->GetFileNames(uid);
    if (files.size() > best.size()) best = files;
  }
  return best;
}

template <class Image>
RawGeometry geometry_of(const Image* image) {
  RawGeometry g;
  const auto size = image->GetLargestPossibleRegion().GetSize();
  for (int a = 0; a < 3; ++a) {
    g.size[a] = static_cast<int>(size[a]);
    g.spacing[a] = image->GetSpacing()[a];
    g.origin[a] = image->GetOrigin()[a];
    for (int b = 0; b < 3; ++b) g.direction[3 * a + b] = image->GetDirection()(a, b);
  }
  return g;
}

}  // namespace

RawInfo read_info(const std::string& path, bool folder) {
  register_io_factories();
  RawInfo info;
  itk::ImageIOBase::Pointer io;
  std::string file = path;
  std::vector<std::string> series;
  if (folder) {
    series = dicom_series_files(path);
    file = series.front();
    io = itk::GDCMImageIO::New();
    info.format = "DICOM";
  } else {
    io = itk::ImageIOFactory::CreateImageIO(path.c_str(), itk::IOFileModeEnum::ReadMode);
    if (!io)
      throw InputError(path,
                       "is not an image medspring can read; expected NIfTI (.nii, .nii.gz), NRRD "
                       "(.nrrd, .nhdr), "
                       "MetaImage (.mha, .mhd) or a DICOM folder");
    const std::string cls = io->GetNameOfClass();
    info.format = cls.find("Nifti") != std::string::npos  ? "NIfTI"
                  : cls.find("Nrrd") != std::string::npos ? "NRRD"
                  : cls.find("Meta") != std::string::npos ? "MetaImage"
                                                          : cls;
  }
  try {
    io->SetFileName(file);
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    throw InputError(path,
                     std::string("cannot read the image header (") + e.GetDescription() + ")");
  }
  // Sizes are checked before they become ints: a header claiming 2^32 voxels along an axis
  // would otherwise wrap to a small or negative size and slip past the memory limit.
  for (unsigned d = 0; d < io->GetNumberOfDimensions(); ++d)
    if (io->GetDimensions(d) > static_cast<itk::SizeValueType>(std::numeric_limits<int>::max()))
      throw InputError(path, "claims " + std::to_string(io->GetDimensions(d)) +
                                 " voxels along axis " + std::to_string(d) + "; expected at most " +
                                 std::to_string(std::numeric_limits<int>::max()));
  info.dimensions = static_cast<int>(io->GetNumberOfDimensions());
  info.components = static_cast<int>(io->GetNumberOfComponents());
  info.pixel_type = itk::ImageIOBase::GetComponentTypeAsString(io->GetComponentType());
  for (unsigned d = 3; d < io->GetNumberOfDimensions();
       ++d)  // each size fits an int, their product need not
    info.extra_volumes = std::min<std::uint64_t>(info.extra_volumes * io->GetDimensions(d),
                                                 std::numeric_limits<int>::max());
  for (int a = 0; a < 2 && a < info.dimensions; ++a)
    info.size_2d[a] = static_cast<int>(io->GetDimensions(a));
  for (int a = 0; a < 3; ++a) {
    const bool has = a < info.dimensions;
    info.geometry.size[a] = has ? static_cast<int>(io->GetDimensions(a)) : 1;
    info.geometry.spacing[a] = has ? io->GetSpacing(a) : 1.0;
    info.geometry.origin[a] = has ? io->GetOrigin(a) : 0.0;
    for (int b = 0; b < 3; ++b)
      info.geometry.direction[3 * b + a] =
          (has && b < info.dimensions) ? io->GetDirection(a)[b] : (a == b ? 1.0 : 0.0);
  }
  if (folder) {
    info.geometry.size[2] = static_cast<int>(series.size());
    info.dimensions = 3;
  }
  return info;
}

void read_voxels(const std::string& path, bool folder, RawGeometry& geometry,
                 std::vector<float>& voxels) {
  register_io_factories();
  using Image = itk::Image<float, 3>;
  Image::Pointer image;
  try {
    if (folder) {
      auto reader = itk::ImageSeriesReader<Image>::New();
      reader->SetImageIO(itk::GDCMImageIO::New());
      reader->SetFileNames(dicom_series_files(path));
      reader->Update();
      image = reader->GetOutput();
    } else {
      auto reader = itk::ImageFileReader<Image>::New();
      reader->SetFileName(path);
      reader->Update();
      image = reader->GetOutput();
    }
  } catch (const itk::ExceptionObject& e) {
    throw InputError(path, std::string("cannot read the voxels (") + e.GetDescription() + ")");
  }
  geometry = geometry_of(image.GetPointer());
  const std::size_t n =
      static_cast<std::size_t>(geometry.size[0]) * geometry.size[1] * geometry.size[2];
  const float* px = image->GetBufferPointer();
  voxels.assign(px, px + n);
}

namespace {

template <class Pixel>
void write_typed(const std::string& path, const RawGeometry& g, const std::vector<float>& voxels) {
  register_io_factories();
  using Image = itk::Image<Pixel, 3>;
  auto img = Image::New();
  typename Image::SizeType size;
  typename Image::SpacingType spacing;
  typename Image::PointType origin;
  typename Image::DirectionType dir;
  for (int a = 0; a < 3; ++a) {
    size[a] = static_cast<itk::SizeValueType>(g.size[a]);
    spacing[a] = g.spacing[a];
    origin[a] = g.origin[a];
    for (int b = 0; b < 3; ++b) dir(a, b) = g.direction[3 * a + b];
  }
  img->SetRegions(typename Image::RegionType(size));
  img->SetSpacing(spacing);
  img->SetOrigin(origin);
  img->SetDirection(dir);
  img->Allocate();
  Pixel* px = img->GetBufferPointer();
  for (std::size_t n = 0; n < voxels.size(); ++n) px[n] = static_cast<Pixel>(voxels[n]);
  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetFileName(path);
  writer->SetInput(img);
  writer->SetUseCompression(true);
  try {
    writer->Update();
  } catch (const itk::ExceptionObject& e) {
    throw InputError(path, std::string("cannot write the image (") + e.GetDescription() + ")");
  }
}

}  // namespace

void write_voxels(const std::string& path, const RawGeometry& geometry,
                  const std::vector<float>& voxels, PixelType type) {
  switch (type) {
    case PixelType::UInt8:
      write_typed<std::uint8_t>(path, geometry, voxels);
      break;
    case PixelType::Int16:
      write_typed<std::int16_t>(path, geometry, voxels);
      break;
    case PixelType::Float32:
      write_typed<float>(path, geometry, voxels);
      break;
  }
}

void write_dicom_series(const std::string& folder, const RawGeometry& g,
                        const std::vector<float>& voxels, const std::string& description) {
  register_io_factories();
  using Slice = itk::Image<std::int16_t, 3>;  // one slice thick, so GDCM writes its 3-D position
  // UIDs under the 2.25 root (a UUID as one decimal number, ISO/IEC 9834-8): unique, no registry.
  std::random_device rd;
  auto uid = [&] {
    std::uint64_t hi = (static_cast<std::uint64_t>(rd()) << 32) ^ rd(),
                  lo = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
    return "2.25." + std::to_string(hi >> 1) + std::to_string(lo % 100000000000ull);
  };
  const std::string study = uid(), series = uid(), frame = uid();
  const std::size_t plane = static_cast<std::size_t>(g.size[0]) * g.size[1];
  for (int k = 0; k < g.size[2]; ++k) {
    auto img = Slice::New();
    Slice::SizeType size;
    size[0] = g.size[0];
    size[1] = g.size[1];
    size[2] = 1;
    Slice::SpacingType spacing;
    Slice::PointType origin;
    Slice::DirectionType dir;
    for (int a = 0; a < 3; ++a) {
      spacing[a] = g.spacing[a];
      // Origin of slice k: origin + k * spacing_z * (third direction column).
      origin[a] = g.origin[a] + k * g.spacing[2] * g.direction[3 * a + 2];
      for (int b = 0; b < 3; ++b) dir(a, b) = g.direction[3 * a + b];
    }
    img->SetRegions(Slice::RegionType(size));
    img->SetSpacing(spacing);
    img->SetOrigin(origin);
    img->SetDirection(dir);
    img->Allocate();
    std::int16_t* px = img->GetBufferPointer();
    for (std::size_t n = 0; n < plane; ++n)
      px[n] = static_cast<std::int16_t>(voxels[k * plane + n]);
    auto& dict = img->GetMetaDataDictionary();
    itk::EncapsulateMetaData<std::string>(dict, "0008|0060", "CT");
    itk::EncapsulateMetaData<std::string>(dict, "0028|0004", "MONOCHROME2");
    itk::EncapsulateMetaData<std::string>(dict, "0020|000d", study);
    itk::EncapsulateMetaData<std::string>(dict, "0020|000e", series);
    itk::EncapsulateMetaData<std::string>(dict, "0020|0052", frame);
    itk::EncapsulateMetaData<std::string>(dict, "0020|0013", std::to_string(k + 1));
    itk::EncapsulateMetaData<std::string>(dict, "0008|103e", description);
    itk::EncapsulateMetaData<std::string>(dict, "0018|0050", std::to_string(g.spacing[2]));
    itk::EncapsulateMetaData<std::string>(dict, "0028|1052",
                                          "0");  // rescale intercept: values are HU
    itk::EncapsulateMetaData<std::string>(dict, "0028|1053", "1");
    auto io = itk::GDCMImageIO::New();
    io->KeepOriginalUIDOn();
    auto writer = itk::ImageFileWriter<Slice>::New();
    char name[32];
    std::snprintf(name, sizeof name, "/slice_%04d.dcm", k);
    writer->SetFileName(folder + name);
    writer->SetInput(img);
    writer->SetImageIO(io);
    writer->UseInputMetaDataDictionaryOn();
    try {
      writer->Update();
    } catch (const itk::ExceptionObject& e) {
      throw InputError(folder,
                       std::string("cannot write the DICOM series (") + e.GetDescription() + ")");
    }
  }
}

}  // namespace medspring::itk_bridge
