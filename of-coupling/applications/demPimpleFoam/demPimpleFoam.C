/*---------------------------------------------------------------------------*\
Application
    demPimpleFoam

Description
    Transient incompressible solver of the volume-averaged (CFD-DEM) equations, PIMPLE
    algorithm, laminar or with OpenFOAM's turbulence models. Per unit fluid mass (p is p/rho):

        d(alpha)/dt + div(alpha U) = 0                      (d(alpha)/dt switchable)

        d(alpha U)/dt + div(alpha U U) - div(alpha nuEff dev2 grad U)
            = -P (grad p - g) - Ksl/rho (U - Us) + fExplicit/rho

    with P = alpha (model A: particles feel the pressure-gradient and viscous forces on the
    DEM side) or P = 1 (model B: those forces stay in the fluid), and g from constant/g (zero
    when absent; then p excludes the hydrostatic part). alpha, Ksl, Us, fExplicit come from
    the DEM through the foamdemCoupling function object every couplingTime; the fluid step
    is fixed and divides couplingTime. Settings: constant/couplingProperties.

    With alpha = 1 and Ksl = 0 the discrete equations are pimpleFoam's (non-consistent,
    static mesh, no MRF).
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "singlePhaseTransportModel.H"
#include "PhaseIncompressibleTurbulenceModel.H"
#include "pimpleControl.H"
#include "fvOptions.H"
#include "uniformDimensionedFields.H"
#include "zeroGradientFvPatchFields.H"

int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Transient incompressible solver of the volume-averaged equations for CFD-DEM,"
        " coupled to the foamdem DEM engine."
    );

    #include "postProcess.H"

    #include "addCheckCaseOptions.H"
    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"
    #include "createControl.H"
    #include "readCouplingProperties.H"
    #include "createFields.H"
    #include "initContinuityErrs.H"

    if (!modelA)
    {
        pShare = dimensionedScalar("one", dimless, 1.0);
    }

    turbulence->validate();

    Info<< "\nStarting time loop\n" << endl;

    while (runTime.run())
    {
        ++runTime;

        Info<< "Time = " << runTime.timeName() << nl << endl;

        // alpha may have changed at a coupling step
        alphaf = fvc::interpolate(alpha);
        if (modelA)
        {
            pShare = alpha;
        }
        #include "dAlphaDt.H"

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

        runTime.write();

        runTime.printExecutionTime(Info);
    }

    Info<< "End\n" << endl;

    return 0;
}
