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

#include "createPhi.H"

label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, pimple.dict(), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());

singlePhaseTransportModel laminarTransport(U, phi);

autoPtr<incompressible::turbulenceModel> turbulence
(
    incompressible::turbulenceModel::New(U, phi, laminarTransport)
);

#include "createFvOptions.H"

// constant/couplingProperties: rho (the force sent to the DEM is in N/m^3), and the mean
// pressure gradient of a periodic box (kinematic; the fluid carries -G, uniform)
IOdictionary couplingProperties
(
    IOobject("couplingProperties", runTime.constant(), mesh, IOobject::MUST_READ,
        IOobject::NO_WRITE)
);
const scalar rhoValue = couplingProperties.get<scalar>("rho");
const dimensionedVector meanPressureGradient
(
    "meanPressureGradient", dimAcceleration,
    couplingProperties.getOrDefault<vector>("meanPressureGradient", Zero)
);
// The solid fraction from which a cell's forcing is carried from step to step (forcing.H).
// Carried, the forcing holds u* = Up in the whole cell at the fixed point; in a cell only
// partly covered that widens the sphere by about half a cell (K +8 % at 8 cells per diameter
// in periodicArray), and at a small lambda it converges over ~1/lambda steps. Cells below it
// get the plain blend each step. 0.5: the cells whose centre is about inside the sphere.
// Only for `forcing blend`; the default `forcing subCell` carries every covered cell.
const scalar carryLambda = couplingProperties.getOrDefault<scalar>("carryLambda", 0.5);
if (carryLambda <= 0 || carryLambda > 1)
{
    FatalIOErrorInFunction(couplingProperties)
        << "carryLambda " << carryLambda << ": expected a solid fraction in (0, 1]"
        << exit(FatalIOError);
}
// The forcing of partly covered cells (forcing.H): subCell, each covered cell held at the
// velocity of its centre's distance from the surface (no threshold); blend, the plain blend
// with carryLambda (kept for comparison)
const word forcingName = couplingProperties.getOrDefault<word>("forcing", "subCell");
if (forcingName != "subCell" && forcingName != "blend")
{
    FatalIOErrorInFunction(couplingProperties)
        << "forcing " << forcingName << ": expected subCell (the default) or blend"
        << exit(FatalIOError);
}
const bool subCellForcing = (forcingName == "subCell");
// Each cell's bounding-box spans, for the plane of its solid fraction (subCell.H)
vectorField cellSpan(mesh.nCells());
forAll(cellSpan, i)
{
    cellSpan[i] = boundBox(mesh.points(), mesh.cellPoints()[i], false).span();
}
if (couplingProperties.getOrDefault<word>("mode", "unresolved") != "resolved")
{
    FatalIOErrorInFunction(couplingProperties)
        << "demIBFoam solves the resolved coupling: expected mode resolved, found mode "
        << couplingProperties.getOrDefault<word>("mode", "unresolved")
        << " (demPimpleFoam solves the unresolved one)" << exit(FatalIOError);
}

// Coupling fields, overwritten by the foamdemCoupling function object every coupling step:
// the solid fraction lambda (0: fluid, 1: inside a particle) and the particles' rigid-body
// velocity Up at the cell centres
volScalarField lambda
(
    IOobject("lambda", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::AUTO_WRITE),
    mesh,
    dimensionedScalar("lambda", dimless, 0),
    zeroGradientFvPatchScalarField::typeName
);

volVectorField Up
(
    IOobject("Up", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::AUTO_WRITE),
    mesh,
    dimensionedVector("Up", dimVelocity, Zero),
    zeroGradientFvPatchVectorField::typeName
);

// The forcing's reaction per unit solid volume summed over the steps of the coupling
// interval; the function object sends its mean and resets it
volVectorField fIBSum
(
    IOobject("fIBSum", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::NO_WRITE),
    mesh,
    dimensionedVector("fIBSum", dimForce/dimVolume, Zero),
    zeroGradientFvPatchVectorField::typeName
);

// The forcing (kinematic, m/s^2; forcing subCell: per unit cell volume, the momentum
// equation carries hIB; forcing blend: per unit solid volume, it carries lambda hIB), kept
// from step to step, each step's forcing adding its correction. In the steady state the
// correction vanishes and the momentum solve itself holds the imposed velocity: the split between the implicit viscous step and the forcing,
// whose error grows with nu deltaT/h^2, drops out (iterated direct forcing in the manner of
// Luo et al. 2007, Phys. Rev. E 76, 066709; Kempe & Froehlich 2012).
volVectorField hIB
(
    IOobject("hIB", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::NO_WRITE),
    mesh,
    dimensionedVector("hIB", dimAcceleration, Zero),
    zeroGradientFvPatchVectorField::typeName
);

// The projection's potential: p's boundary types where they constrain (coupled, fixed
// value: chi 0 there), zero gradient elsewhere
wordList chiTypes(p.boundaryField().size(), zeroGradientFvPatchScalarField::typeName);
forAll(p.boundaryField(), patchi)
{
    const fvPatchScalarField& pp = p.boundaryField()[patchi];
    if (pp.coupled() || isA<emptyFvPatch>(pp.patch()))
    {
        chiTypes[patchi] = pp.type();
    }
    else if (pp.fixesValue())
    {
        chiTypes[patchi] = fixedValueFvPatchScalarField::typeName;
    }
}
volScalarField chi
(
    IOobject("chi", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::NO_WRITE),
    mesh,
    dimensionedScalar("chi", dimVelocity*dimLength, 0),
    chiTypes
);
mesh.setFluxRequired(chi.name());
forAll(chi.boundaryField(), patchi)
{
    if (chi.boundaryField()[patchi].fixesValue())
    {
        chi.boundaryFieldRef()[patchi] == 0;
    }
}
