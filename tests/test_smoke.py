import biasedmin as bm


def test_paper_graph_two_paths():
    g, dest = bm.datasets.paper_graph()
    paths = sorted([i + 1 for i in p] for p in bm.solve(g, dest).all_paths(9))
    assert paths == [[10, 8, 3, 6, 5, 1], [10, 8, 9, 4, 6, 5, 1]]
