// The sub-cell geometry of a partly covered cell, from its solid fraction alone (demIBFoam's
// sub-cell forcing, forcing.H). The interface in cell c is taken as the plane (as PLIC does
// in volume-of-fluid methods) with the outward normal n = -grad(lambda)/|grad(lambda)| (the
// solid's side is where lambda rises) that cuts off the share lambda of the cell's bounding box
// (spans D_i). With u in [0,1]^3 the box's coordinates, each axis turned so that
// m_i = |n_i| D_i >= 0, the plane's signed distance d from the centre (positive: centre in the
// fluid) and the solid side are
//
//     n.(x - x_c) + d < 0   <=>   m.u < alpha,   alpha = M/2 - d,   M = m_1 + m_2 + m_3,
//
// and the share of the box below m.u = alpha is (the inclusion-exclusion form of the volume
// of a cube cut by a plane; Scardovelli & Zaleski 2000, J. Comput. Phys. 164, 228-237, give
// its inverse in closed form)
//
//     F(alpha) = sum over the 8 corners v of [0,1]^3 of (-1)^(v_1+v_2+v_3) max(0, alpha - m.v)^3
//                / (6 m_1 m_2 m_3),
//
// increasing from 0 at alpha = 0 to 1 at alpha = M. d solves F(M/2 - d) = lambda (bisection:
// F is monotone; 60 halvings reach the double's resolution). An m_i of 0 (a face parallel to
// the plane) is raised to 1e-6 M: F is continuous there, and the change of d is below 1e-6 M.

namespace foamdemSubCell
{

inline Foam::scalar boxShareBelow(const Foam::vector& m, const Foam::scalar alpha)
{
    using namespace Foam;
    scalar s = 0;
    for (label c = 0; c < 8; ++c)
    {
        const label b0 = c & 1, b1 = (c >> 1) & 1, b2 = (c >> 2) & 1;
        const scalar t = alpha - (b0*m.x() + b1*m.y() + b2*m.z());
        if (t > 0)
        {
            s += ((b0 + b1 + b2) % 2 ? -1 : 1)*t*t*t;
        }
    }
    return min(max(s/(6*m.x()*m.y()*m.z()), scalar(0)), scalar(1));
}

// The signed distance of the cell centre from the plane of normal n (unit, outward from the
// solid) that leaves the share lambda of the box of spans D on the solid's side.
inline Foam::scalar planeDistance
(
    const Foam::vector& n,
    const Foam::vector& D,
    const Foam::scalar lambda
)
{
    using namespace Foam;
    vector m(mag(n.x())*D.x(), mag(n.y())*D.y(), mag(n.z())*D.z());
    const scalar M = m.x() + m.y() + m.z();
    for (direction i = 0; i < 3; ++i)
    {
        m[i] = max(m[i], 1e-6*M);
    }
    const scalar Mm = m.x() + m.y() + m.z();
    scalar lo = 0, hi = Mm;
    for (label it = 0; it < 60; ++it)
    {
        const scalar mid = 0.5*(lo + hi);
        (boxShareBelow(m, mid) < lambda ? lo : hi) = mid;
    }
    return 0.5*Mm - 0.5*(lo + hi);
}

} // namespace foamdemSubCell
