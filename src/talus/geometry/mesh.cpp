#include "talus/geometry/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include "talus/core/error.hpp"
#include "talus/core/files.hpp"

namespace talus::geometry {

void TriangleMesh::build_edges() {
    std::map<std::pair<int, int>, int> index;
    triangle_edges.resize(triangles.size());
    edge_count = 0;
    for (std::size_t t = 0; t < triangles.size(); ++t) {
        for (int e = 0; e < 3; ++e) {
            int a = triangles[t][e], b = triangles[t][(e + 1) % 3];
            if (a > b) std::swap(a, b);
            auto [it, inserted] = index.try_emplace({a, b}, edge_count);
            if (inserted) ++edge_count;
            triangle_edges[t][e] = it->second;
        }
    }
}

Vec3 TriangleMesh::lower() const {
    Vec3 lo{1e300, 1e300, 1e300};
    for (const auto& v : vertices) lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)};
    return lo;
}

Vec3 TriangleMesh::upper() const {
    Vec3 hi{-1e300, -1e300, -1e300};
    for (const auto& v : vertices) hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
    return hi;
}

namespace {

[[noreturn]] void fail(const std::filesystem::path& file, int line, const std::string& what) {
    throw InputError(Diagnostic{file.string(), line, line > 0 ? 1 : 0, "", what});
}

/// Merges vertices on a grid of the weld tolerance (neighbouring buckets checked).
class Welder {
public:
    Welder(TriangleMesh& mesh, Real tol) : m_mesh(mesh), m_tol(tol > 0 ? tol : 1e-12) {}
    int add(const Vec3& v) {
        const auto key = [&](Real c) { return static_cast<std::int64_t>(std::floor(c / m_tol)); };
        const std::int64_t kx = key(v.x), ky = key(v.y), kz = key(v.z);
        for (std::int64_t dx = -1; dx <= 1; ++dx)
            for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dz = -1; dz <= 1; ++dz) {
                    auto it = m_buckets.find(hash(kx + dx, ky + dy, kz + dz));
                    if (it == m_buckets.end()) continue;
                    for (int idx : it->second)
                        if (norm(m_mesh.vertices[static_cast<std::size_t>(idx)] - v) <= m_tol) return idx;
                }
        const int idx = static_cast<int>(m_mesh.vertices.size());
        m_mesh.vertices.push_back(v);
        m_buckets[hash(kx, ky, kz)].push_back(idx);
        return idx;
    }

private:
    static std::uint64_t hash(std::int64_t x, std::int64_t y, std::int64_t z) {
        return static_cast<std::uint64_t>(x) * 73856093ULL ^ static_cast<std::uint64_t>(y) * 19349663ULL ^
               static_cast<std::uint64_t>(z) * 83492791ULL;
    }
    TriangleMesh& m_mesh;
    Real m_tol;
    std::unordered_map<std::uint64_t, std::vector<int>> m_buckets;
};

void add_triangle(TriangleMesh& mesh, Welder& welder, const Vec3 v[3]) {
    std::array<int, 3> t{welder.add(v[0]), welder.add(v[1]), welder.add(v[2])};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return;  // degenerate after welding
    mesh.triangles.push_back(t);
}

}  // namespace

TriangleMesh read_stl(const std::filesystem::path& file, Real weld_tolerance) {
    std::ifstream in(file, std::ios::binary);
    if (!in) fail(file, 0, "cannot open the STL file");
    std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    TriangleMesh mesh;
    Welder welder(mesh, weld_tolerance);
    // Binary STL: 80-byte header, uint32 count, 50 bytes per facet. Some ASCII exporters
    // also start with "solid", so the size test decides.
    if (data.size() >= 84) {
        std::uint32_t count = 0;
        std::memcpy(&count, data.data() + 80, 4);
        if (data.size() == 84 + 50ULL * count) {
            for (std::uint32_t f = 0; f < count; ++f) {
                const char* rec = data.data() + 84 + 50ULL * f;
                Vec3 v[3];
                for (int k = 0; k < 3; ++k) {
                    float xyz[3];
                    std::memcpy(xyz, rec + 12 + 12 * k, 12);
                    v[k] = {xyz[0], xyz[1], xyz[2]};
                }
                add_triangle(mesh, welder, v);
            }
            if (mesh.triangles.empty()) fail(file, 0, "the STL file has no non-degenerate triangles");
            mesh.build_edges();
            return mesh;
        }
    }
    if (data.rfind("solid", 0) != 0) {
        fail(file, 0, "not an STL file: a binary STL's size must be 84 + 50 x facets, an ASCII STL starts with \"solid\"");
    }
    // ASCII: solid, then facets of "facet normal / outer loop / 3 x vertex / endloop / endfacet",
    // then endsolid. A file cut short (a copy that stopped, a disk that filled) must not pass
    // as a wall with fewer facets, so the structure is followed to its end.
    std::istringstream text(data);
    std::string line;
    int line_no = 0, vertices = -1, facet_line = 0, facets = 0;  // vertices: -1 outside a loop
    bool in_facet = false, ended = false;
    Vec3 v[3];
    while (std::getline(text, line)) {
        ++line_no;
        std::istringstream ls(line);
        std::string word;
        if (!(ls >> word)) continue;
        if (ended) fail(file, line_no, fmt::format("\"{}\" after endsolid; expected the end of the file", word));
        if (word == "facet") {
            if (in_facet) fail(file, line_no, fmt::format("a facet begins inside the facet of line {}; expected endfacet first", facet_line));
            in_facet = true;
            facet_line = line_no;
        } else if (word == "outer") {
            if (!in_facet || vertices >= 0) fail(file, line_no, "\"outer loop\" outside a facet");
            vertices = 0;
        } else if (word == "vertex") {
            if (!in_facet) fail(file, line_no, "a vertex outside a facet");
            if (vertices < 0) vertices = 0;  // some exporters leave out "outer loop"
            if (vertices >= 3) fail(file, line_no, "a facet has more than 3 vertices");
            Real x, y, z;
            if (!(ls >> x >> y >> z)) fail(file, line_no, "expected \"vertex X Y Z\"");
            v[vertices++] = {x, y, z};
        } else if (word == "endloop") {
            if (vertices != 3) fail(file, line_no, "a facet needs exactly 3 vertices");
            add_triangle(mesh, welder, v);
            vertices = -1;
        } else if (word == "endfacet") {
            if (!in_facet) fail(file, line_no, "endfacet outside a facet");
            if (vertices == 3)
                add_triangle(mesh, welder, v);  // without "endloop"
            else if (vertices >= 0)
                fail(file, line_no, "a facet needs exactly 3 vertices");
            vertices = -1;
            in_facet = false;
            ++facets;
        } else if (word == "endsolid") {
            if (in_facet) fail(file, line_no, fmt::format("endsolid inside the facet of line {}", facet_line));
            ended = true;
        }
    }
    if (in_facet)
        fail(file, line_no,
             fmt::format("the file ends inside the facet that begins on line {} (no endfacet): it is truncated; "
                         "expected the whole file, ending with endsolid",
                         facet_line));
    if (!ended) fail(file, line_no, "the file ends without endsolid: it is truncated; expected the whole file, ending with endsolid");
    if (facets == 0) fail(file, line_no, "the STL file has no facet; expected at least one triangle");
    if (mesh.triangles.empty()) fail(file, line_no, "every facet of the STL file is degenerate; expected triangles with area");
    mesh.build_edges();
    return mesh;
}

void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh) {
    std::string out(84 + 50 * mesh.triangles.size(), '\0');
    std::snprintf(out.data(), 80, "talus mesh");
    const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
    std::memcpy(out.data() + 80, &count, 4);
    char* rec = out.data() + 84;
    for (const auto& t : mesh.triangles) {
        const Vec3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
        const Vec3& b = mesh.vertices[static_cast<std::size_t>(t[1])];
        const Vec3& c = mesh.vertices[static_cast<std::size_t>(t[2])];
        const Vec3 n = normalized(cross(b - a, c - a));
        const float xyz[12] = {float(n.x), float(n.y), float(n.z), float(a.x), float(a.y), float(a.z),
                               float(b.x), float(b.y), float(b.z), float(c.x), float(c.y), float(c.z)};
        std::memcpy(rec, xyz, 48);  // then a zero attribute count
        rec += 50;
    }
    write_file_atomically(file, out);
}

}  // namespace talus::geometry
