#include "talus/io/vtk.hpp"

#include <cstdint>
#include <cstring>
#include <fmt/format.h>
#include <functional>
#include <sstream>
#include <cmath>

#include "talus/core/files.hpp"

namespace talus::io {

namespace {

std::string base64(const unsigned char* data, std::size_t n) {
    static const char* tbl = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((n + 2) / 3 * 4);
    for (std::size_t i = 0; i < n; i += 3) {
        const std::uint32_t b =
            (std::uint32_t(data[i]) << 16) | (i + 1 < n ? std::uint32_t(data[i + 1]) << 8 : 0) | (i + 2 < n ? std::uint32_t(data[i + 2]) : 0);
        out += tbl[(b >> 18) & 63];
        out += tbl[(b >> 12) & 63];
        out += i + 1 < n ? tbl[(b >> 6) & 63] : '=';
        out += i + 2 < n ? tbl[b & 63] : '=';
    }
    return out;
}

/// The VTKFile element's opening tag: byte counts are UInt64, so that an array over 4 GiB (a
/// few hundred million particles' positions) does not wrap.
constexpr const char* vtk_file_tag = "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";

/// One binary DataArray: a UInt64 byte count header then the values, all base64-encoded.
template <class T>
void data_array(std::ostream& out, const char* type, const std::string& name, int components, const std::vector<T>& values) {
    const std::uint64_t bytes = values.size() * sizeof(T);
    std::vector<unsigned char> buf(sizeof bytes + bytes);
    std::memcpy(buf.data(), &bytes, sizeof bytes);
    if (bytes) std::memcpy(buf.data() + sizeof bytes, values.data(), bytes);
    out << fmt::format("        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"binary\">\n", type, name, components);
    out << "          " << base64(buf.data(), buf.size()) << "\n        </DataArray>\n";
}

std::vector<double> flat(const Vec3* v, std::size_t n) {
    std::vector<double> out(n * 3);
    for (std::size_t i = 0; i < n; ++i) {
        out[3 * i] = v[i].x;
        out[3 * i + 1] = v[i].y;
        out[3 * i + 2] = v[i].z;
    }
    return out;
}

/// One PolyData piece: points, cells of one kind ("Polys" or "Lines") as connectivity and
/// offsets, and optional point and cell data (with the name of their default scalars).
struct PolyData {
    std::vector<double> points;  // x, y, z per point
    std::vector<std::int64_t> connectivity, offsets;
    const char* cells = "Polys";
    const char* point_scalars = nullptr;
    std::function<void(std::ostream&)> point_data;
    const char* cell_scalars = nullptr;
    std::function<void(std::ostream&)> cell_data;

    /// A line from point a to point b, both added.
    void add_line(const Vec3& a, const Vec3& b) {
        points.insert(points.end(), {a.x, a.y, a.z, b.x, b.y, b.z});
        connectivity.push_back(static_cast<std::int64_t>(connectivity.size()));
        connectivity.push_back(static_cast<std::int64_t>(connectivity.size()));
        offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
    }
};

void write_polydata(const std::filesystem::path& file, const PolyData& d) {
    std::ostringstream out;
    out << "<?xml version=\"1.0\"?>\n" << vtk_file_tag;
    out << fmt::format("  <PolyData>\n    <Piece NumberOfPoints=\"{}\" NumberOf{}=\"{}\">\n", d.points.size() / 3, d.cells, d.offsets.size());
    if (d.point_data) {
        out << fmt::format("      <PointData Scalars=\"{}\">\n", d.point_scalars);
        d.point_data(out);
        out << "      </PointData>\n";
    }
    out << "      <Points>\n";
    data_array(out, "Float64", "position", 3, d.points);
    out << fmt::format("      </Points>\n      <{}>\n", d.cells);
    data_array(out, "Int64", "connectivity", 1, d.connectivity);
    data_array(out, "Int64", "offsets", 1, d.offsets);
    out << fmt::format("      </{}>\n", d.cells);
    if (d.cell_data) {
        out << fmt::format("      <CellData Scalars=\"{}\">\n", d.cell_scalars);
        d.cell_data(out);
        out << "      </CellData>\n";
    }
    out << "    </Piece>\n  </PolyData>\n</VTKFile>\n";
    write_file_atomically(file, out.str());
}

/// A field as a DataArray: Int32 or Float64.
void field_array(std::ostream& out, const run::Field& f) {
    if (f.integral)
        data_array(out, "Int32", f.name, f.components, f.integer);
    else
        data_array(out, "Float64", f.name, f.components, f.real);
}

}  // namespace

void write_particles_vtp(const std::filesystem::path& file, const run::ParticleView& p, const std::vector<run::Field>& fields) {
    const std::size_t n = p.count;
    AtomicFile file_out(file);  // streamed: the frame is never whole in memory
    std::ostream& out = file_out.stream();
    out << "<?xml version=\"1.0\"?>\n" << vtk_file_tag;
    out << fmt::format("  <PolyData>\n    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\">\n", n, n);
    out << "      <Points>\n";
    data_array(out, "Float64", "position", 3, flat(p.position, n));
    out << "      </Points>\n      <Verts>\n";
    std::vector<std::int64_t> conn(n), offs(n);
    for (std::size_t i = 0; i < n; ++i) {
        conn[i] = static_cast<std::int64_t>(i);
        offs[i] = static_cast<std::int64_t>(i + 1);
    }
    data_array(out, "Int64", "connectivity", 1, conn);
    data_array(out, "Int64", "offsets", 1, offs);
    out << "      </Verts>\n      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
    data_array(out, "Int64", "id", 1, std::vector<std::int64_t>(p.id, p.id + n));
    data_array(out, "Float64", "radius", 1, std::vector<double>(p.radius, p.radius + n));
    data_array(out, "Float64", "velocity", 3, flat(p.velocity, n));
    std::vector<Vec3> disp(n);
    for (std::size_t i = 0; i < n; ++i) disp[i] = p.position[i] - p.initial_position[i];
    data_array(out, "Float64", "displacement", 3, flat(disp.data(), n));
    data_array(out, "Int32", "group", 1, std::vector<std::int32_t>(p.group, p.group + n));
    for (const run::Field& f : fields) field_array(out, f);
    out << "      </PointData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    file_out.commit();
}

void write_walls_vtp(const std::filesystem::path& file, const std::vector<run::Boundary>& boundaries, double extent) {
    PolyData d;
    std::vector<std::int32_t> wall_id;
    int wid = 0;
    for (const auto& w : boundaries) {  // planes first, then meshes, as the solver numbers walls
        if (!w.plane_normal) continue;
        const Vec3 n = *w.plane_normal;
        const Vec3 t1 = normalized(std::fabs(n.x) < 0.9 ? cross(n, Vec3{1, 0, 0}) : cross(n, Vec3{0, 1, 0}));
        const Vec3 t2 = cross(n, t1);
        const auto base = static_cast<std::int64_t>(d.points.size() / 3);
        for (int k = 0; k < 4; ++k) {
            const Real a = (k == 0 || k == 3) ? -extent : extent, b = (k < 2) ? -extent : extent;
            const Vec3 q = *w.plane_point + a * t1 + b * t2;
            d.points.insert(d.points.end(), {q.x, q.y, q.z});
        }
        for (int k = 0; k < 4; ++k) d.connectivity.push_back(base + k);
        d.offsets.push_back(static_cast<std::int64_t>(d.connectivity.size()));
        wall_id.push_back(wid++);
    }
    for (const auto& w : boundaries) {
        if (!w.mesh || w.mesh->grid) continue;
        const geometry::TriangleMesh& m = *w.mesh;
        const auto base = static_cast<std::int64_t>(d.points.size() / 3);
        for (const auto& v : m.vertices) d.points.insert(d.points.end(), {v.x, v.y, v.z});
        for (const auto& t : m.triangles) {
            for (int k = 0; k < 3; ++k) d.connectivity.push_back(base + t[static_cast<std::size_t>(k)]);
            d.offsets.push_back(static_cast<std::int64_t>(d.connectivity.size()));
            wall_id.push_back(wid);
        }
        ++wid;
    }
    d.cell_scalars = "wall";
    d.cell_data = [&](std::ostream& out) { data_array(out, "Int32", "wall", 1, wall_id); };
    write_polydata(file, d);
}

void write_lines_vtp(const std::filesystem::path& file, const run::LineSeries& lines) {
    PolyData d;
    d.cells = "Lines";
    for (std::size_t k = 0; k + 1 < lines.ends.size(); k += 2) d.add_line(lines.ends[k], lines.ends[k + 1]);
    d.cell_scalars = lines.scalars.c_str();
    d.cell_data = [&](std::ostream& out) {
        for (const run::Field& f : lines.cell_data) field_array(out, f);
    };
    write_polydata(file, d);
}

void write_mesh_vtp(const std::filesystem::path& file, const geometry::TriangleMesh& mesh) {
    PolyData d;
    std::vector<double> elevation;
    for (const auto& v : mesh.vertices) {
        d.points.insert(d.points.end(), {v.x, v.y, v.z});
        elevation.push_back(v.z);
    }
    for (const auto& t : mesh.triangles) {
        for (int k = 0; k < 3; ++k) d.connectivity.push_back(t[static_cast<std::size_t>(k)]);
        d.offsets.push_back(static_cast<std::int64_t>(d.connectivity.size()));
    }
    d.point_scalars = "elevation";
    d.point_data = [&](std::ostream& out) { data_array(out, "Float64", "elevation", 1, elevation); };
    write_polydata(file, d);
}

void write_pvd(const std::filesystem::path& file, const std::vector<PvdEntry>& entries) {
    std::ostringstream out;
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n";
    for (const auto& e : entries) out << fmt::format("    <DataSet timestep=\"{:.9g}\" group=\"\" part=\"0\" file=\"{}\"/>\n", e.time, e.file);
    out << "  </Collection>\n</VTKFile>\n";
    write_file_atomically(file, out.str());
}

}  // namespace talus::io
