#include "bedInletPressureFvPatchScalarField.H"
#include "addToRunTimeSelectionTable.H"
#include "volFields.H"
#include "IOdictionary.H"

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const fvPatch& p, const DimensionedField<scalar, volMesh>& iF
)
:
    zeroGradientFvPatchScalarField(p, iF),
    closure_("extrapolated")
{}

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const fvPatch& p, const DimensionedField<scalar, volMesh>& iF, const dictionary& dict
)
:
    zeroGradientFvPatchScalarField(p, iF, dict),
    closure_(dict.getOrDefault<word>("closure", "extrapolated"))
{
    if (closure_ != "extrapolated" && closure_ != "momentum")
    {
        FatalIOErrorInFunction(dict)
            << "patch " << p.name() << ": closure " << closure_ << " is not known; expected"
            << " extrapolated (p_b from the first two cells) or momentum (from the first"
            << " cell's momentum balance)" << exit(FatalIOError);
    }
    if (closure_ == "momentum")
    {
        const IOdictionary props
        (
            IOobject("couplingProperties", p.boundaryMesh().mesh().time().constant(),
                p.boundaryMesh().mesh(), IOobject::MUST_READ, IOobject::NO_WRITE, false)
        );
        rho_ = props.get<scalar>("rho");
        modelA_ = (props.getOrDefault<word>("model", "A") == "A");
    }
}

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const bedInletPressureFvPatchScalarField& ptf,
    const fvPatch& p,
    const DimensionedField<scalar, volMesh>& iF,
    const fvPatchFieldMapper& mapper
)
:
    zeroGradientFvPatchScalarField(ptf, p, iF, mapper),
    closure_(ptf.closure_), rho_(ptf.rho_), modelA_(ptf.modelA_)
{}

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const bedInletPressureFvPatchScalarField& ptf
)
:
    zeroGradientFvPatchScalarField(ptf),
    closure_(ptf.closure_), rho_(ptf.rho_), modelA_(ptf.modelA_)
{}

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const bedInletPressureFvPatchScalarField& ptf, const DimensionedField<scalar, volMesh>& iF
)
:
    zeroGradientFvPatchScalarField(ptf, iF),
    closure_(ptf.closure_), rho_(ptf.rho_), modelA_(ptf.modelA_)
{}

void Foam::bedInletPressureFvPatchScalarField::findAcross() const
{
    const fvMesh& mesh = patch().boundaryMesh().mesh();
    const labelUList& fc = patch().faceCells();
    const vectorField nf(patch().nf());
    const cellList& cells = mesh.cells();
    const labelUList& own = mesh.owner();
    const labelUList& nei = mesh.neighbour();
    const vectorField& Sf = mesh.faceAreas();
    across_.setSize(fc.size(), -1);
    forAll(fc, i)
    {
        const label c = fc[i];
        // the opposite face: outward normal (from c) most anti-parallel to the patch normal
        scalar best = -0.5;
        forAll(cells[c], j)
        {
            const label f = cells[c][j];
            const vector out = (own[f] == c ? Sf[f] : -Sf[f])/mag(Sf[f]);
            const scalar cosine = out & nf[i];
            if (cosine < best)
            {
                best = cosine;
                across_[i] = mesh.isInternalFace(f) ? (own[f] == c ? nei[f] : own[f]) : -1;
            }
        }
    }
}

void Foam::bedInletPressureFvPatchScalarField::evaluate(const Pstream::commsTypes)
{
    if (!updated())
    {
        updateCoeffs();
    }
    if (across_.size() != size())
    {
        findAcross();
    }
    const fvMesh& mesh = patch().boundaryMesh().mesh();
    const scalarField& pi = primitiveField();
    const labelUList& fc = patch().faceCells();
    const vectorField& C = mesh.C().primitiveField();
    const vectorField Cf(patch().Cf());
    const vectorField nf(patch().nf());
    scalarField& pb = *this;
    if (closure_ == "momentum" && mesh.foundObject<volScalarField>("Ksl"))
    {
        // the first cell's steady momentum balance gives its pressure gradient
        const scalarField& alpha = mesh.lookupObject<volScalarField>("alpha");
        const scalarField& Ksl = mesh.lookupObject<volScalarField>("Ksl");
        const vectorField& U = mesh.lookupObject<volVectorField>("U");
        const vectorField& Us = mesh.lookupObject<volVectorField>("Us");
        const vectorField& fExp = mesh.lookupObject<volVectorField>("fExplicit");
        forAll(fc, i)
        {
            const label c = fc[i];
            const scalar share = modelA_ ? alpha[c] : 1.0;
            const vector gradp = (fExp[c] - Ksl[c]*(U[c] - Us[c]))/(rho_*share);
            pb[i] = pi[c] + (gradp & (Cf[i] - C[c]));
        }
        fvPatchScalarField::evaluate();
        return;
    }
    forAll(fc, i)
    {
        const label c = fc[i];
        const label o = across_[i];
        if (o < 0)
        {
            pb[i] = pi[c];
            continue;
        }
        const scalar sc = nf[i] & (C[c] - Cf[i]);
        const scalar so = nf[i] & (C[o] - Cf[i]);
        pb[i] = pi[c] - sc*(pi[o] - pi[c])/(so - sc);
    }
    fvPatchScalarField::evaluate();
}

namespace Foam
{
    makePatchTypeField(fvPatchScalarField, bedInletPressureFvPatchScalarField);
}

void Foam::bedInletPressureFvPatchScalarField::write(Ostream& os) const
{
    zeroGradientFvPatchScalarField::write(os);
    os.writeEntry("closure", closure_);
}
