"""The paper's evaluation method for facial retargeting (paper §5; specs/evaluation-method.md).

Respondents rate every video on six 0–5 emotion scales; ratings form one contingency table per
video type and intended emotion; tables are normalised to the reference videos' row totals and
compared with the generalised Jaccard coefficient. This package holds the study design, the
LimeSurvey round trip, the tables, the statistics and the report. Pure numpy/scipy (matplotlib
only for the report's figures).
"""
