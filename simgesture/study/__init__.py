"""The misclassification-impact study: many missions under many recognisers, scored and
compared (``simgesture study``)."""
