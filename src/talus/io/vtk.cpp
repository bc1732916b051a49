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
        const std::uint32_t b = (std::uint32_t(data[i]) << 16) | (i + 1 < n ? std::uint32_t(data[i + 1]) << 8 : 0) |
                                (i + 2 < n ? std::uint32_t(data[i + 2]) : 0);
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

std::vector<double> flat(const std::vector<Vec3>& v) {
    std::vector<double> out(v.size() * 3);
    for (std::size_t i = 0; i < v.size(); ++i) {
        out[3 * i] = v[i].x;
        out[3 * i + 1] = v[i].y;
        out[3 * i + 2] = v[i].z;
    }
    return out;
}

bool wants(const std::vector<std::string>& fields, const char* f) {
    for (const auto& s : fields)
        if (s == f) return true;
    return false;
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

}  // namespace

void write_particles_vtp(const std::filesystem::path& file, const dem::Solver& solver, const std::vector<std::string>& fields) {
    const dem::Particles& p = solver.particles;
    const std::size_t n = p.size();
    std::ostringstream out;
    out << "<?xml version=\"1.0\"?>\n" << vtk_file_tag;
    out << fmt::format("  <PolyData>\n    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\">\n", n, n);
    out << "      <Points>\n";
    data_array(out, "Float64", "position", 3, flat(p.position));
    out << "      </Points>\n      <Verts>\n";
    std::vector<std::int64_t> conn(n), offs(n);
    for (std::size_t i = 0; i < n; ++i) { conn[i] = static_cast<std::int64_t>(i); offs[i] = static_cast<std::int64_t>(i + 1); }
    data_array(out, "Int64", "connectivity", 1, conn);
    data_array(out, "Int64", "offsets", 1, offs);
    out << "      </Verts>\n      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
    data_array(out, "Int64", "id", 1, p.id);
    data_array(out, "Float64", "radius", 1, p.radius);
    data_array(out, "Float64", "velocity", 3, flat(p.velocity));
    std::vector<Vec3> disp(n);
    for (std::size_t i = 0; i < n; ++i) disp[i] = p.position[i] - p.initial_position[i];
    data_array(out, "Float64", "displacement", 3, flat(disp));
    data_array(out, "Int32", "group", 1, p.group);
    if (wants(fields, "material")) data_array(out, "Int32", "material", 1, p.material);
    if (wants(fields, "angular_velocity")) data_array(out, "Float64", "angular_velocity", 3, flat(p.angular_velocity));
    if (wants(fields, "force")) data_array(out, "Float64", "force", 3, flat(p.force));
    if (wants(fields, "path_length")) data_array(out, "Float64", "path_length", 1, p.path_length);
    if (wants(fields, "speed")) {
        std::vector<double> s(n);
        for (std::size_t i = 0; i < n; ++i) s[i] = norm(p.velocity[i]);
        data_array(out, "Float64", "speed", 1, s);
    }
    // With friction laws, each particle's friction coefficient and mean normal stress.
    if (!solver.friction_models.empty() || wants(fields, "friction")) data_array(out, "Float64", "friction", 1, solver.friction_field());
    if (!solver.friction_models.empty() || wants(fields, "normal_stress")) data_array(out, "Float64", "normal_stress", 1, solver.normal_stress_field());
    out << "      </PointData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    write_file_atomically(file, out.str());
}

void write_walls_vtp(const std::filesystem::path& file, const dem::Solver& solver, double extent) {
    PolyData d;
    std::vector<std::int32_t> wall_id;
    int wid = 0;
    for (const auto& w : solver.planes) {
        const Vec3 n = w.normal;
        const Vec3 t1 = normalized(std::fabs(n.x) < 0.9 ? cross(n, Vec3{1, 0, 0}) : cross(n, Vec3{0, 1, 0}));
        const Vec3 t2 = cross(n, t1);
        const auto base = static_cast<std::int64_t>(d.points.size() / 3);
        for (int k = 0; k < 4; ++k) {
            const Real a = (k == 0 || k == 3) ? -extent : extent, b = (k < 2) ? -extent : extent;
            const Vec3 q = w.point + a * t1 + b * t2;
            d.points.insert(d.points.end(), {q.x, q.y, q.z});
        }
        for (int k = 0; k < 4; ++k) d.connectivity.push_back(base + k);
        d.offsets.push_back(static_cast<std::int64_t>(d.connectivity.size()));
        wall_id.push_back(wid++);
    }
    for (const auto& m : solver.meshes) {
        if (m.mesh.grid) continue;
        const auto base = static_cast<std::int64_t>(d.points.size() / 3);
        for (const auto& v : m.mesh.vertices) d.points.insert(d.points.end(), {v.x, v.y, v.z});
        for (const auto& t : m.mesh.triangles) {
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

void write_bonds_vtp(const std::filesystem::path& file, const dem::Solver& solver) {
    const auto& p = solver.particles;
    PolyData d;
    d.cells = "Lines";
    std::vector<double> fn, fs, when;
    std::vector<std::int32_t> state;
    for (const dem::Bond& b : solver.bonds) {
        d.add_line(p.position[static_cast<std::size_t>(b.i)], p.position[static_cast<std::size_t>(b.j)]);
        state.push_back(b.broken);
        fn.push_back(b.state.normal_force);
        fs.push_back(norm(b.state.shear_force));
        when.push_back(b.broken ? b.broken_at : -1.0);
    }
    d.cell_scalars = "state";
    d.cell_data = [&](std::ostream& out) {
        data_array(out, "Int32", "state", 1, state);
        data_array(out, "Float64", "normal_force", 1, fn);
        data_array(out, "Float64", "shear_force", 1, fs);
        data_array(out, "Float64", "broken_at", 1, when);
    };
    write_polydata(file, d);
}

void write_anchors_vtp(const std::filesystem::path& file, const dem::Solver& solver) {
    PolyData d;
    d.cells = "Lines";
    std::vector<double> tension;
    std::vector<std::int32_t> state;
    for (const dem::Anchor& a : solver.anchors) {
        d.add_line(solver.particles.position[static_cast<std::size_t>(a.i)], a.ground);
        state.push_back(a.broken);
        tension.push_back(a.broken ? 0.0 : a.tension);
    }
    d.cell_scalars = "state";
    d.cell_data = [&](std::ostream& out) {
        data_array(out, "Int32", "state", 1, state);
        data_array(out, "Float64", "tension", 1, tension);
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
    for (const auto& e : entries)
        out << fmt::format("    <DataSet timestep=\"{:.9g}\" group=\"\" part=\"0\" file=\"{}\"/>\n", e.time, e.file);
    out << "  </Collection>\n</VTKFile>\n";
    write_file_atomically(file, out.str());
}

}  // namespace talus::io
