/*---------------------------------------------------------------------------*\
Application
    demIBFoam

Description
    Transient incompressible PIMPLE solver for resolved CFD-DEM (particles larger than the
    cells): the fluid fills the whole domain, particles included (a fictitious domain), and
    after each fluid step a direct-forcing step imposes the particles' rigid-body velocity in
    the cells they cover. Per unit fluid mass (p is p/rho):

        dU/dt + div(U U) - div(nuEff dev2 grad U) = -grad p - G + lambda hIB,    div U = 0

    solved as pimpleFoam does (G: couplingProperties meanPressureGradient, the mean pressure
    gradient of a periodic box, kinematic; zero by default). Then, with lambda the solid
    fraction of each cell and Up the particles' velocity there (both from the DEM through the
    foamdemCoupling function object, every couplingTime):

        U** = U_target in the covered cells (Up where wholly covered; below)   (forcing)
        laplacian(chi) = div(U**),  U = U** - grad chi,  p += chi/deltaT   (projection)

    so the velocity is again divergence-free and the pressure consistent with it. The
    forcing is iterated from step to step (Luo et al. 2007): the momentum equation carries
    lambda hIB, hIB the forcing per unit solid volume, and each step adds its correction, so
    in a steady state the momentum solve itself holds the imposed velocity (with the forcing
    applied only after the implicit viscous step, a fixed sphere in Stokes flow at
    nu deltaT/h^2 = 6 lost 84 % of its drag). What a partly covered cell is held at
    (couplingProperties `forcing`, forcing.H):

      subCell (default): every covered cell, each at the velocity its centre has at its
        distance d from the surface, U = Up + t(2 - t) W_1 + t(t - 1)/2 W_2 (t = d/delta,
        W_k = U - Up at k cells off the surface along the normal; d from the plane of the
        cell's solid fraction, subCell.H): the no-slip surface where the sphere is, whatever
        a cell's share, with no threshold; the correction (U - U*)/(lambda deltaT);
      blend (2026-12-20): U** = (1 - lambda) U* + lambda Up, hIB += (Up - U*)/deltaT, carried
        only where lambda >= carryLambda (0.5): its threshold set the drag (periodic array
        at 16 cells per diameter: K -7.2 % at 0.5, +0.9 % at 0.1, while the spinning
        sphere's torque went from -15.5 % to +9.9 %), kept for comparison.

    The momentum taken from the fluid of a cell in a step is rho lambda hIB deltaT per unit
    volume; its reaction per unit solid volume,

        fIB = -rho hIB                                        [N/m^3]

    is summed over the fluid steps of the coupling interval (field fIBSum) and the function
    object sends its mean to the DEM, which gives sphere p the momentum-exchange force
    sum_c phi_pc V_c fIB_c (phi_pc: the share of cell c the sphere covers) and the torque
    about its centre (src/coupling/driver/resolved.rs).
    The equations above without lambda: pimpleFoam's.

    A sibling of demPimpleFoam rather than a mode of it: the volume-averaged equations
    (alpha, Ksl) have no term in common with these beyond pimpleFoam's, and demPimpleFoam
    stays as it is, bit for bit. Direct forcing in this form: Uhlmann (2005), J. Comput. Phys.
    209, 448-476; the projection after the forcing as in fictitious-domain solvers (e.g.
    Glowinski et al. 1999, Int. J. Multiphase Flow 25, 755-794).
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "singlePhaseTransportModel.H"
#include "turbulentTransportModel.H"
#include "pimpleControl.H"
#include "fvOptions.H"
#include "zeroGradientFvPatchFields.H"
#include "fixedValueFvPatchFields.H"
#include "emptyFvPatch.H"
#include "interpolationCellPoint.H"
#include "subCell.H"

int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Transient incompressible solver for resolved CFD-DEM (direct forcing in a"
        " fictitious domain), coupled to the foamdem DEM engine."
    );

    #include "postProcess.H"

    #include "addCheckCaseOptions.H"
    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"
    #include "createControl.H"
    #include "createFields.H"
    #include "initContinuityErrs.H"

    turbulence->validate();

    Info<< "\nStarting time loop\n" << endl;

    while (runTime.run())
    {
        ++runTime;

        Info<< "Time = " << runTime.timeName() << nl << endl;

        while (pimple.loop())
        {
            #include "UEqn.H"

            while (pimple.correct())
            {
                #include "pEqn.H"
            }

            if (pimple.turbCorr())
            {
                laminarTransport.correct();
                turbulence->correct();
            }
        }

        #include "forcing.H"

        runTime.write();

        runTime.printExecutionTime(Info);
    }

    Info<< "End\n" << endl;

    return 0;
}
