#include "bedInletPressureFvPatchScalarField.H"
#include "addToRunTimeSelectionTable.H"
#include "volFields.H"

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const fvPatch& p, const DimensionedField<scalar, volMesh>& iF
)
:
    zeroGradientFvPatchScalarField(p, iF)
{}

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const fvPatch& p, const DimensionedField<scalar, volMesh>& iF, const dictionary& dict
)
:
    zeroGradientFvPatchScalarField(p, iF, dict)
{}

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const bedInletPressureFvPatchScalarField& ptf,
    const fvPatch& p,
    const DimensionedField<scalar, volMesh>& iF,
    const fvPatchFieldMapper& mapper
)
:
    zeroGradientFvPatchScalarField(ptf, p, iF, mapper)
{}

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const bedInletPressureFvPatchScalarField& ptf
)
:
    zeroGradientFvPatchScalarField(ptf)
{}

Foam::bedInletPressureFvPatchScalarField::bedInletPressureFvPatchScalarField
(
    const bedInletPressureFvPatchScalarField& ptf, const DimensionedField<scalar, volMesh>& iF
)
:
    zeroGradientFvPatchScalarField(ptf, iF)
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
