Info<< "Reading field p (kinematic, p/rho)\n" << endl;
volScalarField p
(
    IOobject("p", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE),
    mesh
);

Info<< "Reading field U\n" << endl;
volVectorField U
(
    IOobject("U", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE),
    mesh
);

// Coupling fields, overwritten by the foamdemCoupling function object every coupling step;
// without it the solver is pimpleFoam (alpha 1, Ksl 0). alpha is read when the start time
// has it (a run resumed from a coupled run's time folder: the voidage of the interval before,
// which the first exchange keeps as old time, so d(alpha)/dt continues as without the stop).
volScalarField alpha
(
    IOobject("alpha", runTime.timeName(), mesh, IOobject::READ_IF_PRESENT, IOobject::AUTO_WRITE),
    mesh,
    dimensionedScalar("alpha", dimless, 1),
    zeroGradientFvPatchScalarField::typeName
);

volScalarField Ksl
(
    IOobject("Ksl", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::AUTO_WRITE),
    mesh,
    dimensionedScalar("Ksl", dimDensity/dimTime, 0),
    zeroGradientFvPatchScalarField::typeName
);

volVectorField Us
(
    IOobject("Us", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::AUTO_WRITE),
    mesh,
    dimensionedVector("Us", dimVelocity, Zero),
    zeroGradientFvPatchVectorField::typeName
);

volVectorField fExplicit
(
    IOobject("fExplicit", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::AUTO_WRITE),
    mesh,
    dimensionedVector("fExplicit", dimForce/dimVolume, Zero),
    zeroGradientFvPatchVectorField::typeName
);

// Gravity, optional (constant/g): the fluid carries pShare*g, so p holds the hydrostatic part
// and the DEM's pressure-gradient force includes buoyancy (model A); in model B the fluid's g
// is the reaction of the buoyancy the DEM applies itself. Without g, p excludes it.
uniformDimensionedVectorField g
(
    IOobject("g", runTime.constant(), mesh, IOobject::READ_IF_PRESENT, IOobject::NO_WRITE),
    dimensionedVector("g", dimAcceleration, Zero)
);
const bool gravity = (mag(g.value()) > 0);

// The share of the pressure gradient the fluid carries: alpha (model A) or 1 (model B)
volScalarField pShare
(
    IOobject("pShare", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::NO_WRITE),
    alpha
);

// d(alpha)/dt of continuity, or 0 when ddtAlpha is off; alpha changes between steps only
volScalarField dAlphaDt
(
    IOobject("dAlphaDt", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::NO_WRITE),
    mesh,
    dimensionedScalar("dAlphaDt", dimless/dimTime, 0)
);

#include "createPhi.H"

surfaceScalarField alphaf("alphaf", fvc::interpolate(alpha));

// The flux of fluid volume, alpha phi, carries momentum and is what continuity conserves
surfaceScalarField alphaPhi
(
    IOobject("alphaPhi", runTime.timeName(), mesh, IOobject::READ_IF_PRESENT, IOobject::AUTO_WRITE),
    alphaf*phi
);
// read from the start time when written there (a resumed run: the flux as solved, which
// alphaf*phi gives only to round-off), so the run continues with the same bits

label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, pimple.dict(), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());

singlePhaseTransportModel laminarTransport(U, phi);

autoPtr<PhaseIncompressibleTurbulenceModel<singlePhaseTransportModel>> turbulence
(
    PhaseIncompressibleTurbulenceModel<singlePhaseTransportModel>::New
    (
        alpha, U, alphaPhi, phi, laminarTransport
    )
);

#include "createFvOptions.H"
