/*---------------------------------------------------------------------------*\
    foamdem: superficialVelocityInlet (see the header for the equation and use).
\*---------------------------------------------------------------------------*/
#include "superficialVelocityInletFvPatchVectorField.H"
#include "addToRunTimeSelectionTable.H"
#include "volFields.H"

namespace Foam
{

superficialVelocityInletFvPatchVectorField::superficialVelocityInletFvPatchVectorField
(
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF
)
:
    fixedValueFvPatchVectorField(p, iF),
    superficial_(),
    alphaName_("alpha")
{}

superficialVelocityInletFvPatchVectorField::superficialVelocityInletFvPatchVectorField
(
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF,
    const dictionary& dict
)
:
    fixedValueFvPatchVectorField(p, iF, dict, false),
    superficial_(Function1<vector>::New("superficialVelocity", dict)),
    alphaName_(dict.lookupOrDefault<word>("alpha", "alpha"))
{
    if (dict.found("value"))
    {
        fvPatchVectorField::operator=(vectorField("value", dict, p.size()));
    }
    else
    {
        fvPatchVectorField::operator=
        (
            superficial_->value(this->db().time().timeOutputValue())
        );
    }
}

superficialVelocityInletFvPatchVectorField::superficialVelocityInletFvPatchVectorField
(
    const superficialVelocityInletFvPatchVectorField& ptf,
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF,
    const fvPatchFieldMapper& mapper
)
:
    fixedValueFvPatchVectorField(ptf, p, iF, mapper),
    superficial_(ptf.superficial_.clone()),
    alphaName_(ptf.alphaName_)
{}

superficialVelocityInletFvPatchVectorField::superficialVelocityInletFvPatchVectorField
(
    const superficialVelocityInletFvPatchVectorField& ptf
)
:
    fixedValueFvPatchVectorField(ptf),
    superficial_(ptf.superficial_.clone()),
    alphaName_(ptf.alphaName_)
{}

superficialVelocityInletFvPatchVectorField::superficialVelocityInletFvPatchVectorField
(
    const superficialVelocityInletFvPatchVectorField& ptf,
    const DimensionedField<vector, volMesh>& iF
)
:
    fixedValueFvPatchVectorField(ptf, iF),
    superficial_(ptf.superficial_.clone()),
    alphaName_(ptf.alphaName_)
{}

void superficialVelocityInletFvPatchVectorField::updateCoeffs()
{
    if (updated())
    {
        return;
    }
    const vector us = superficial_->value(this->db().time().timeOutputValue());
    if (db().foundObject<volScalarField>(alphaName_))
    {
        const fvPatchScalarField& alphab =
            patch().lookupPatchField<volScalarField, scalar>(alphaName_);
        if (gMin(alphab) <= 0)
        {
            FatalErrorInFunction
                << "patch " << patch().name() << " of field " << internalField().name()
                << ": " << alphaName_ << " = " << gMin(alphab)
                << " on the patch; superficialVelocityInlet needs " << alphaName_
                << " > 0 (U_b = U_s/alpha_b)" << exit(FatalError);
        }
        vectorField ub(alphab.size());
        forAll(ub, facei)
        {
            ub[facei] = us/alphab[facei];
        }
        operator==(ub);
    }
    else
    {
        operator==(us);
    }
    fixedValueFvPatchVectorField::updateCoeffs();
}

void superficialVelocityInletFvPatchVectorField::write(Ostream& os) const
{
    fvPatchVectorField::write(os);
    superficial_->writeData(os);
    os.writeEntryIfDifferent<word>("alpha", "alpha", alphaName_);
    writeEntry("value", os);
}

makePatchTypeField
(
    fvPatchVectorField,
    superficialVelocityInletFvPatchVectorField
);

} // End namespace Foam
