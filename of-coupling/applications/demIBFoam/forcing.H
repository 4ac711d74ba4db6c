// Direct forcing: the particles' motion imposed in every cell they cover, the forcing hIB
// carried from step to step and updated by each step's correction, the
// momentum taken from the fluid recorded as its reaction on the solid, fIB = -rho hIB (N/m^3
// per unit solid volume), then a projection restores div U = 0. Two forms (couplingProperties
// `forcing`, createFields.H):
//
// subCell (the default): every covered cell is carried, each to the velocity a cell centre
//   has at its distance from the surface. The velocity relative to the sphere, W = U - Up, is
//   zero on the surface and, over a few cells, a smooth function of the distance from it (the
//   no-slip wall's near field); so in a cell whose centre lies at the signed distance d from
//   the surface (positive in the fluid, subCell.H: the plane of its solid fraction) it takes
//   the quadratic through 0 on the surface and W at two image points, one and two cells off
//   the surface along the outward normal n (t = d/delta):
//
//       U_target = Up + t (2 - t) W_1 + t (t - 1)/2 W_2,   W_k = W(x_s + k delta n),
//       x_s = x_c - d n,   delta = V_c^(1/3),
//
//   W interpolated cell-point. Quadratic, not linear: around a sphere of 4 cells' radius the
//   profile bends within a cell (Stokes flow past a sphere: W_tangential ~ 1.5 e - 2.25 e^2,
//   e = distance/a; the line through the first image point alone puts W 14 % low half a
//   cell off the wall at 8 cells per diameter, the quadratic 4 %). Wholly covered cells take
//   Up; uncovered cells are free.
//   A centre inside the solid (d < 0) takes the profile's extension, as a ghost cell does in
//   sharp-interface methods (Tseng & Ferziger 2003, J. Comput. Phys. 192, 593-623; the
//   reconstruction along the normal of Fadlun et al. 2000, J. Comput. Phys. 161, 35-60), so
//   the no-slip surface sits where the sphere is, to within the plane's fit of a cell,
//   whatever the cell's share: no threshold. Here hIB is the forcing per unit cell volume
//   (the momentum equation carries hIB, UEqn.H), corrected by (U_target - U*)/deltaT, and the
//   cell takes U_target; its reaction per unit solid volume is -rho hIB/lambda.
// blend (the forcing of 2026-12-20, for comparison): U** = (1 - lambda) U* + lambda Up, hIB
//   updated by (Up - U*)/deltaT and kept only where lambda >= carryLambda.
{
    const scalar dt = runTime.deltaTValue();
    const scalarField& l = lambda.primitiveField();
    const vectorField& up = Up.primitiveField();
    vectorField& u = U.primitiveFieldRef();
    vectorField& fs = fIBSum.primitiveFieldRef();
    vectorField& h = hIB.primitiveFieldRef();
    label nCovered = 0;
    if (subCellForcing)
    {
        // the normal from lambda's gradient, W's point values for the interpolation
        const volVectorField gradLambda(fvc::grad(lambda));
        const volVectorField Wrel("Wrel", U - Up);
        interpolationCellPoint<vector> interpW(Wrel);
        const vectorField& C = mesh.C().primitiveField();
        const scalarField& V = mesh.V();
        label nNoImage = 0;
        forAll(u, i)
        {
            if (!(l[i] > 0))
            {
                h[i] = Zero;
                continue;
            }
            vector target = up[i];
            const scalar gm = mag(gradLambda[i]);
            if (l[i] < 1 && gm > VSMALL)
            {
                const vector n = -gradLambda[i]/gm;
                const scalar d = foamdemSubCell::planeDistance(n, cellSpan[i], l[i]);
                const scalar delta = Foam::cbrt(V[i]);
                const scalar t = d/delta;
                const point x1 = C[i] + (delta - d)*n;
                const point x2 = x1 + delta*n;
                const label k1 = mesh.findCell(x1);
                const label k2 = k1 >= 0 ? mesh.findCell(x2) : -1;
                if (k2 >= 0)
                {
                    // the quadratic through W = 0 on the surface and the two image points
                    target = up[i] + t*(2 - t)*interpW.interpolate(x1, k1)
                        + 0.5*t*(t - 1)*interpW.interpolate(x2, k2);
                }
                else if (k1 >= 0)
                {
                    // the second image point off this processor's mesh: the line
                    target = up[i] + t*interpW.interpolate(x1, k1);
                }
                else
                {
                    // the image point off this processor's mesh: the cell takes Up
                    ++nNoImage;
                }
            }
            // hIB per unit cell volume here (UEqn.H): carried across an exchange, where lambda
            // changes as the sphere moves, a cell's source stays what it was (per unit solid
            // volume, a cell barely covered before would take 1/lambda times its source)
            h[i] += (target - u[i])/dt;
            fs[i] -= rhoValue*h[i]/l[i];
            u[i] = target;
            ++nCovered;
        }
        reduce(nNoImage, sumOp<label>());
        if (nNoImage > 0)
        {
            Info<< "demIBFoam: " << nNoImage << " partly covered cells had their image point"
                << " off the mesh (held at Up)" << endl;
        }
    }
    else
    {
        forAll(u, i)
        {
            if (l[i] > 0)
            {
                // the correction of this step, then the momentum the forcing took from the
                // fluid in it per unit solid volume: lambda hIB dt by the momentum equation's
                // source, lambda (Up - U*) by the blend; hIB after the update is both over dt
                h[i] += (up[i] - u[i])/dt;
                fs[i] -= rhoValue*h[i];
                u[i] = (1 - l[i])*u[i] + l[i]*up[i];
                // carried only where the cell is mostly solid (carryLambda, createFields.H)
                if (l[i] < carryLambda)
                {
                    h[i] = Zero;
                }
                ++nCovered;
            }
            else
            {
                h[i] = Zero;
            }
        }
    }
    if (returnReduce(nCovered, sumOp<label>()) > 0)
    {
        U.correctBoundaryConditions();
        // The forced field is not divergence-free: project it, laplacian(chi) = div(U**).
        // chi's flux correction keeps phi conservative; U follows with grad chi and p takes
        // chi/dt, the pressure impulse of the projection, so the next step starts consistent.
        phi = fvc::flux(U);
        fvScalarMatrix chiEqn(fvm::laplacian(chi) == fvc::div(phi));
        chiEqn.setReference(pRefCell, 0);
        chiEqn.solve(mesh.solver("chi"));
        phi -= chiEqn.flux();
        U -= fvc::grad(chi);
        U.correctBoundaryConditions();
        p += chi/runTime.deltaT();
        p.correctBoundaryConditions();
    }
}
