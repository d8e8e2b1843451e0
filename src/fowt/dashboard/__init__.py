"""The Panel dashboard of a results folder: trajectories against the ensemble, events, distributions.

In three layers, each importing only those before it:

1. **Catalog** (:mod:`fowt.dashboard.catalog`, :mod:`fowt.dashboard.studies`): the results
   folder's STAC catalog is the only list of files the dashboard may open; a multi-study folder's
   ``studies.json`` names the study folders, each with its catalog;
2. **Data** (:mod:`fowt.dashboard.channels`, :mod:`fowt.dashboard.data`): the products, read
   lazily and shared by the sessions; a missing product is a problem stated in words;
3. **State and views** (:mod:`fowt.dashboard.state`, :mod:`fowt.dashboard.figures`,
   :mod:`fowt.dashboard.views`): what a session shows, the Bokeh figures and the Panel page.

Only the third layer needs the ``dashboard`` extra (Panel, Bokeh, param); :mod:`fowt.dashboard.server`
builds the ``panel serve`` command without it and :mod:`fowt.dashboard.app` is the served script.
"""
